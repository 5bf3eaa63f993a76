"""Write docs/tutorial.ipynb (the cells below; outputs are made by running it, e.g. in CI:
tests/test_tutorial.py).  python docs/make_tutorial.py"""

import nbformat as nbf

nb = nbf.v4.new_notebook()
md, code = nbf.v4.new_markdown_cell, nbf.v4.new_code_cell
nb.cells = [
md("""# alphacontours tutorial: from a sketch to an application

A rough vector sketch → its **shape** (Alpha Contours, Myronova et al. 2023) → a
**triangle mesh** whose vertices include every stroke sample → the **Laplacian** and
mass matrix → an **application** (eigenfunctions, heat flow), all on the sketch that
ships with the package. Each cell shows its result as a picture (`_repr_svg_`) or a
plot. CI runs this notebook (`tests/test_tutorial.py`), so every cell works.

Coordinates are the sketch's own: SVG files have **y pointing down**, and the pictures
are drawn that way."""),
code("""%matplotlib inline
import numpy as np

import alphacontours as ac
from alphacontours.demo import DEMO_SVG

sketch = ac.load(DEMO_SVG)     # .svg, .scap, .m, _curves.m, .json or .npz
print(sketch)
sketch                          # a notebook shows the strokes"""),
md("""## 1. The shape

`alpha_contours` picks the automatic alpha (the radius under which gaps between strokes
are closed) and returns the contours: exteriors counter-clockwise, holes clockwise."""),
code("""shape = ac.alpha_contours(sketch)
print(shape)
wall, sky = [80.0, 300.0], [30.0, 100.0]
print("inside: a point of the left wall, a point of the sky ->", shape.contains([wall, sky]))
shape"""),
md("""## 2. The mesh

A constrained Delaunay triangulation whose vertices include **every stroke sample**:
`mesh.stroke_vertices[i]` maps stroke `i`'s samples to vertices, so a function on the
mesh restricts to the strokes by indexing. Like libigl, `V, F = mesh` unpacks the
vertex and triangle arrays."""),
code("""mesh = shape.triangulate()
V, F = mesh
print(mesh)
print(V.shape, F.shape, "stroke samples:", sum(map(len, mesh.stroke_vertices)))
mesh"""),
md("""## 3. Operators

`ac.laplacian(mesh)` returns `(L, M)` like `robust_laplacian.mesh_laplacian(V, F)`:
`L` is the **stiffness** matrix, by default the intrinsic Delaunay Laplacian with
mollification (well conditioned on the needle triangles of sketch meshes;
`ac.laplacian(mesh, "cotan")` gives the paper's plain cotangent one), symmetric positive
semi-definite with
`L @ 1 = 0` (the sign of robust_laplacian, `L = -igl.cotmatrix`); `M` is the lumped
mass matrix in sketch units squared. The Laplace operator is `-M^-1 L`."""),
code("""L, M = ac.laplacian(mesh)
x = V[:, 0]
print("max |L 1|        =", abs(L @ np.ones(len(V))).max())
print("x' L x / area    =", x @ (L @ x) / mesh.area, "(|grad x|^2 = 1)")
print("sum of M / area  =", M.sum() / mesh.area)"""),
md("""## 4. Eigenfunctions on the strokes (paper Fig. 12)

The smallest eigenpairs of `L phi = lambda M phi` (Neumann boundary). The first is
constant (lambda = 0); `plot_field` draws any per-vertex field on the mesh or, with
`on="strokes"`, on the stroke samples only."""),
code("""evals, evecs = ac.eigenpairs(mesh, 6)
print("eigenvalues (1/units^2):", np.round(evals, 8))
title = f"eigenfunction 2, lambda = {evals[2]:.3g}"
ax = ac.plot_field(mesh, evecs[:, 2], on="strokes", title=title)
ax.figure"""),
code("""ax = ac.plot_field(mesh, evecs[:, 2], title="the same function on the whole shape")
ax.figure"""),
md("""## 5. An application: heat flow (paper Fig. 20)

A unit of heat at a point of the house's left wall diffuses inside the shape. After
`t = 2000` units² it has spread over about `sqrt(4 t) ≈ 90` units: the house is warm, the
tree (joined to the house only through the ground line) has received almost nothing."""),
code("""res = ac.heat(mesh, (80.0, 300.0), t=2000.0)
print(f"total heat {res.total_heat:.6f}, source vertex {res.source_vertex}")
tree = V[:, 0] > 330
print(f"max temperature on the house {res.u[~tree].max():.3g}, on the tree {res.u[tree].max():.3g}")
ax = ac.plot_field(mesh, np.log10(np.maximum(res.u, 1e-12)), on="strokes", symmetric=False,
                   cmap="plasma", vmin=-8, title="log10 temperature on the strokes")
ax.figure"""),
md("""## 6. Export

Mesh files are written **upright** (y up, `(x, -y, 0)`, faces counter-clockwise seen
from +z) so they open the right way up in MeshLab, ParaView or Blender; the frame is
stated in the file header. `.npz` keeps everything in sketch coordinates. The same mesh
goes to meshio and trimesh objects."""),
code("""mesh.save("tutorial_mesh.obj")
print(open("tutorial_mesh.obj").readline().strip())
m = mesh.to_meshio()
print(m)
# mesh.to_trimesh() when trimesh is installed"""),
md("""The command line does the same steps: `alphacontours shape`, `mesh`, `eigs`, `heat`,
... (see `docs/cli.md`)."""),
]
nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
nb.metadata["language_info"] = {"name": "python"}
nbf.write(nb, str(__import__("pathlib").Path(__file__).with_name("tutorial.ipynb")))
