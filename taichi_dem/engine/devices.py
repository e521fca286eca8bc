"""What compute devices this machine has, asked of the drivers themselves (ctypes; no Taichi).

``cuda_devices()``: the names of the CUDA devices (libcuda's driver API); ``cuda_memory()``:
the first one's memory in bytes. ``vulkan_devices()``:
(name, kind) of every Vulkan physical device (libvulkan's loader), kind one of "discrete",
"integrated", "virtual", "cpu" (a software driver such as Mesa's llvmpipe/lavapipe) or
"other". A missing library or a failing call means no such device. These feed the
backend choice (backend.py) and the device name a run records; each is asked once per
process.
"""

import ctypes
import ctypes.util
import functools

_VK_KINDS = {0: "other", 1: "integrated", 2: "discrete", 3: "virtual", 4: "cpu"}
GPU_KINDS = ("discrete", "integrated", "virtual")


def _load(*names):
    for name in names:
        path = ctypes.util.find_library(name) or name
        try:
            return ctypes.CDLL(path)
        except OSError:
            continue
    return None


@functools.cache
def cuda_devices() -> tuple[str, ...]:
    lib = _load("cuda", "libcuda.so.1")
    if lib is None or lib.cuInit(0) != 0:
        return ()
    count = ctypes.c_int(0)
    if lib.cuDeviceGetCount(ctypes.byref(count)) != 0:
        return ()
    names = []
    for k in range(count.value):
        dev = ctypes.c_int(0)
        buf = ctypes.create_string_buffer(256)
        if lib.cuDeviceGet(ctypes.byref(dev), k) == 0 and lib.cuDeviceGetName(buf, 256, dev) == 0:
            names.append(buf.value.decode(errors="replace"))
    return tuple(names)


@functools.cache
def cuda_memory() -> int | None:
    """Bytes of memory of the first CUDA device (cuDeviceTotalMem: no context is made), None
    where there is none or the driver does not say."""
    lib = _load("cuda", "libcuda.so.1")
    if lib is None or lib.cuInit(0) != 0:
        return None
    dev, total = ctypes.c_int(0), ctypes.c_size_t(0)
    try:
        if lib.cuDeviceGet(ctypes.byref(dev), 0) != 0 or lib.cuDeviceTotalMem_v2(ctypes.byref(total), dev) != 0:
            return None
    except AttributeError:  # a driver without the call
        return None
    return total.value or None


class _InstanceInfo(ctypes.Structure):  # VkInstanceCreateInfo
    _fields_ = [("sType", ctypes.c_uint32), ("pNext", ctypes.c_void_p), ("flags", ctypes.c_uint32),
                ("pApplicationInfo", ctypes.c_void_p), ("enabledLayerCount", ctypes.c_uint32),
                ("ppEnabledLayerNames", ctypes.c_void_p), ("enabledExtensionCount", ctypes.c_uint32),
                ("ppEnabledExtensionNames", ctypes.c_void_p)]


@functools.cache
def vulkan_devices() -> tuple[tuple[str, str], ...]:
    lib = _load("vulkan", "libvulkan.so.1")
    if lib is None:
        return ()
    info = _InstanceInfo(sType=1)  # VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO
    instance = ctypes.c_void_p()
    if lib.vkCreateInstance(ctypes.byref(info), None, ctypes.byref(instance)) != 0:
        return ()
    out = []
    try:
        count = ctypes.c_uint32(0)
        if lib.vkEnumeratePhysicalDevices(instance, ctypes.byref(count), None) == 0 and count.value:
            handles = (ctypes.c_void_p * count.value)()
            if lib.vkEnumeratePhysicalDevices(instance, ctypes.byref(count), handles) == 0:
                for handle in handles[:count.value]:
                    props = ctypes.create_string_buffer(4096)  # VkPhysicalDeviceProperties (~824 bytes)
                    lib.vkGetPhysicalDeviceProperties(ctypes.c_void_p(handle), props)
                    kind = int.from_bytes(props.raw[16:20], "little")
                    name = props.raw[20:276].split(b"\0", 1)[0].decode(errors="replace")
                    out.append((name, _VK_KINDS.get(kind, "other")))
    finally:
        lib.vkDestroyInstance(instance, None)
    return tuple(out)


def describe() -> str:
    """One line naming every device found, for error messages."""
    cuda = cuda_devices()
    vk = vulkan_devices()
    parts = [f"CUDA: {', '.join(cuda)}" if cuda else "no CUDA device"]
    parts.append(f"Vulkan: {', '.join(f'{n} ({k})' for n, k in vk)}" if vk else "no Vulkan device")
    return "; ".join(parts) + "; the CPU"
