"""``python -m taichi_dem.schema``: the command of taichi_dem/apps/schema.py."""
if __name__ == "__main__":
    import sys

    from taichi_dem.apps.schema import main

    sys.exit(main())
