"""Shading: material node graphs as flat programs over registers (in the
spirit of Cycles' SVM), evaluated on batches of surface points by a
compiled interpreter, and the closure weights they output.

- `opcodes.py`: the instruction set, shared with the add-on's compiler.
- `program.py`: `ShaderProgram` (one material) and `ProgramTable` (all of
  a scene's, packed for the kernel), images packed as RGBA.
- `kernel.py`: the interpreter (`run_programs`).
- `ops_color.py`, `ops_texture.py`: the compiled node functions.
- `inputs.py`: a batch's per-point inputs from ray hits and the geometry.
- `table.py`: `MaterialTable`, what the renderer asks of materials.
"""
