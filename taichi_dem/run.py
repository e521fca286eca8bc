"""``python -m taichi_dem.run``: the command of taichi_dem/apps/run.py."""
if __name__ == "__main__":
    import sys

    from taichi_dem.apps.run import main

    sys.exit(main())
