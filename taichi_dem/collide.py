"""``python -m taichi_dem.collide``: the command of taichi_dem/apps/collide.py."""
if __name__ == "__main__":
    import sys

    from taichi_dem.apps.collide import main

    sys.exit(main())
