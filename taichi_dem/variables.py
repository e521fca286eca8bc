"""``python -m taichi_dem.variables``: prints the variable tables of docs/reference/outputs.md
(from taichi_dem/recording/variables.py)."""
if __name__ == "__main__":
    from taichi_dem.recording.variables import markdown

    print(markdown(), end="")
