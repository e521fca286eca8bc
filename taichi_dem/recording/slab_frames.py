"""Animation frames: the particles of a vertical slab |y| < h/2 through the axis, gathered
on the device (docs/MODEL.md §10.4). Only the slab's particles move to the host: x, z, v_z
in float32 and their ids, in memory-slot order. The gather is a compaction by fixed blocks of
slots (counts per block, offsets in block order, then each block writes its members in slot
order), so a frame is the same on every run and backend."""

import taichi as ti


@ti.data_oriented
class FrameSlab:
    BLOCK = 256

    def __init__(self, n: int, half_width: float):
        self.n, self.half_width = n, half_width
        nblock = -(-n // self.BLOCK)
        self.block_count = ti.field(ti.i32, nblock)
        self.block_start = ti.field(ti.i32, nblock + 1)
        self.xzv = ti.Vector.field(3, ti.f32, n)
        self.ids = ti.field(ti.i32, n)

    @ti.kernel
    def _gather(self, x: ti.template(), v: ti.template(), ids: ti.template()):
        size, h, nblock = ti.static(self.BLOCK, self.half_width, self.block_count.shape[0])
        for b in range(nblock):
            m = 0
            for i in range(b * size, ti.min((b + 1) * size, self.n)):
                if ti.abs(x[i][1]) < h:
                    m += 1
            self.block_count[b] = m
        ti.loop_config(serialize=True)
        for b in range(nblock):
            self.block_start[b + 1] = self.block_start[b] + self.block_count[b]
        for b in range(nblock):
            k = self.block_start[b]
            for i in range(b * size, ti.min((b + 1) * size, self.n)):
                if ti.abs(x[i][1]) < h:
                    self.xzv[k] = ti.Vector([ti.cast(x[i][0], ti.f32), ti.cast(x[i][2], ti.f32),
                                             ti.cast(v[i][2], ti.f32)])
                    self.ids[k] = ids[i]
                    k += 1

    def take(self, state) -> dict:
        """The slab's particles now: ``id``, ``x``, ``z``, ``vz`` (arrays of equal length)."""
        self._gather(state.x, state.v, state.ids)
        m = int(self.block_start[self.block_count.shape[0]])
        xzv = self.xzv.to_numpy()[:m]
        return {"id": self.ids.to_numpy()[:m], "x": xzv[:, 0], "z": xzv[:, 1], "vz": xzv[:, 2]}


__all__ = ["FrameSlab"]
