"""``python -m taichi_dem.sweep``: the command of taichi_dem/apps/sweep.py."""
if __name__ == "__main__":
    import sys

    from taichi_dem.apps.sweep import main

    sys.exit(main())
