"""``python -m taichi_dem.variables``: prints the README's variable tables (taichi_dem/recording/variables.py)."""
if __name__ == "__main__":
    from taichi_dem.recording.variables import markdown

    print(markdown(), end="")
