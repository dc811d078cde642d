#!/usr/bin/env python3
"""Writes the dispersion example scenes (docs/dispersion.md):

- data/meshes/brilliant.obj and data/scenes/gem.toml: a round brilliant cut in
  diamond (57% table, 34.5 degree crown, 40.75 degree pavilion, the proportions of
  Tolkowsky's ideal cut), over a dark floor, lit by small bright studio panels;
- data/scenes/checker_sphere.toml: an N-SF11 glass sphere over a checkerboard;
- data/scenes/absorbing.toml: coloured glass (Beer-Lambert) of two thicknesses,
  and an air bubble inside glass (nested media).

Run from the repository root: python3 data/tools/make_dispersion_scenes.py
"""

import math
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def brilliant(path):
    table_r = 0.57
    crown_h = math.tan(math.radians(34.5)) * (1.0 - table_r)
    pavilion_d = math.tan(math.radians(40.75)) * 1.0
    v = []
    table = [(table_r * math.cos(math.radians(45 * i + 22.5)), crown_h, table_r * math.sin(math.radians(45 * i + 22.5))) for i in range(8)]
    girdle = [(math.cos(math.radians(22.5 * j + 11.25)), 0.0, math.sin(math.radians(22.5 * j + 11.25))) for j in range(16)]
    v = table + girdle + [(0.0, -pavilion_d, 0.0), (0.0, crown_h, 0.0)]
    T = lambda i: i % 8 + 1
    G = lambda j: 8 + j % 16 + 1
    culet, top = 25, 26
    faces = []
    for i in range(8):
        faces.append((top, T(i + 1), T(i)))                      # table (a fan)
        faces.append((T(i), G(2 * i + 1), G(2 * i)))              # crown: star and kite facets
        faces.append((T(i), T(i + 1), G(2 * i + 1)))
        faces.append((T(i + 1), G(2 * i + 2), G(2 * i + 1)))
    for j in range(16):
        faces.append((G(j), G(j + 1), culet))                     # pavilion
    # Orient every face outward (the centre of the stone is inside).
    centre = (0.0, (crown_h - pavilion_d) / 4.0, 0.0)
    out = []
    for f in faces:
        a, b, c = (v[k - 1] for k in f)
        n = cross(sub(b, a), sub(c, a))
        m = tuple((a[k] + b[k] + c[k]) / 3 - centre[k] for k in range(3))
        out.append(f if dot(n, m) > 0 else (f[0], f[2], f[1]))
    lines = ["# A round brilliant cut (data/tools/make_dispersion_scenes.py)"]
    lines += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in v]
    lines += [f"f {a} {b} {c}" for a, b, c in out]
    path.write_text("\n".join(lines) + "\n")


def sub(a, b):
    return tuple(a[k] - b[k] for k in range(3))


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot(a, b):
    return sum(a[k] * b[k] for k in range(3))


def quad(x0, z0, x1, z1, y, material):
    return (f'[[shapes]]\ntype = "quad"\nvertices = [[{x0}, {y}, {z0}], [{x0}, {y}, {z1}], '
            f'[{x1}, {y}, {z1}], [{x1}, {y}, {z0}]]\nmaterial = "{material}"\n')


def gem(path):
    s = ["# A round brilliant in diamond: fire from dispersion, and total internal",
         "# reflection. Written by data/tools/make_dispersion_scenes.py.", "",
         "background = { rgb = [0.03, 0.03, 0.05] }", "", "[render]", "spp = 4", 'mode = "physical"',
         "# The panels are large: wavelengths can share a path over 0.6 degrees",
         "# (docs/dispersion.md, 'Strategies compared').", "dispersion_tolerance = 0.6", "",
         "[camera]", "position = [0, 2.2, 2.6]", "look_at = [0, 0.45, 0]", "fov = 30",
         "resolution = [640, 480]", "",
         "[materials.diamond]", "transmission = 1", 'ior = "diamond"', "",
         "[materials.floor]", "diffuse = 0.25", "specular = 0.05", "exponent = 50", "",
         "[materials.panel]", "emission = { illuminant = \"D65\", scale = 6 }", "",
         "[[lights]]", 'type = "point"', "position = [2, 5, 3]",
         'intensity = { illuminant = "D65", scale = 20 }', "",
         "[[shapes]]", 'type = "mesh"', 'file = "../meshes/brilliant.obj"', 'material = "diamond"',
         "smooth = false", "transform = { scale = 0.6, translate = [0, 0.45, 0] }", ""]
    s.append(quad(-6, -6, 6, 6, -0.1, "floor"))
    # Small bright panels all around and above: their images, split into
    # spectra by the stone, are its fire.
    for k in range(14):
        a = math.radians(360 / 14 * k + 8)
        r, y = 2.2 + 0.6 * (k % 2), 2.0 + 1.2 * (k % 3)
        cx, cz = r * math.cos(a), r * math.sin(a)
        tx, tz = -math.sin(a) * 0.3, math.cos(a) * 0.3
        s.append(f'[[shapes]]\ntype = "quad"\nvertices = [[{cx - tx:.4f}, {y - 0.3}, {cz - tz:.4f}], '
                 f'[{cx + tx:.4f}, {y - 0.3}, {cz + tz:.4f}], [{cx + tx:.4f}, {y + 0.3}, {cz + tz:.4f}], '
                 f'[{cx - tx:.4f}, {y + 0.3}, {cz - tz:.4f}]]\nmaterial = "panel"\n')
    path.write_text("\n".join(s))


def checker(path):
    s = ["# An N-SF11 glass sphere over a checkerboard: the board seen through the",
         "# sphere, upside down, with coloured fringes at the tile edges.",
         "# Written by data/tools/make_dispersion_scenes.py.", "",
         "background = { rgb = [0.6, 0.7, 0.9] }", "", "[render]", "spp = 4", 'mode = "physical"',
         "# The tiles are large: wavelengths can share a path over 0.6 degrees",
         "# (docs/dispersion.md, 'Strategies compared').", "dispersion_tolerance = 0.6", "",
         "[camera]", "position = [0, 2.2, 4.2]", "look_at = [0, 0.6, 0]", "fov = 38",
         "resolution = [640, 480]", "",
         "[materials.glass]", "transmission = 1", 'ior = "N-SF11"', "",
         "[materials.white]", "diffuse = 0.85", "ambient = 0.3", "",
         "[materials.black]", "diffuse = 0.03", "ambient = 0.3", "",
         "[[lights]]", 'type = "point"', "position = [3, 6, 4]",
         'intensity = { illuminant = "D65", scale = 120 }',
         'ambient = { illuminant = "D65", scale = 0.6 }', "",
         "[[shapes]]", 'type = "sphere"', "center = [0, 0.8, 0]", "radius = 0.8", 'material = "glass"', ""]
    n, size = 12, 0.5
    for i in range(n):
        for j in range(n):
            x0, z0 = (i - n / 2) * size, (j - n / 2) * size
            s.append(quad(x0, z0, x0 + size, z0 + size, 0, "white" if (i + j) % 2 == 0 else "black"))
    path.write_text("\n".join(s))


def absorbing(path):
    s = ["# Coloured glass by Beer-Lambert absorption: the same green glass, thin and",
         "# thick, and their coloured shadows; at the right an air bubble inside a glass",
         "# ball (nested media). Written by data/tools/make_dispersion_scenes.py.", "",
         "background = { rgb = [0.8, 0.85, 0.9] }", "", "[render]", "spp = 4", 'mode = "physical"', "",
         "[camera]", "position = [0, 2.0, 5.0]", "look_at = [0, 0.7, 0]", "fov = 36",
         "resolution = [640, 360]", "",
         "[materials.green]", "transmission = 1", "ior = 1.52",
         "transmittance = { rgb = [0.35, 0.85, 0.45] }", "transmittance_distance = 0.5", "",
         "[materials.clear]", "transmission = 1", 'ior = "N-BK7"', "",
         "[materials.bubble]", "transmission = 1", "ior = 1", "priority = 1", "",
         "[materials.floor]", "diffuse = 0.8", "ambient = 0.2", "",
         "[[lights]]", 'type = "point"', "position = [1, 6, 3]",
         'intensity = { illuminant = "D65", scale = 60 }',
         'ambient = { illuminant = "D65", scale = 0.5 }', "",
         "[[shapes]]", 'type = "sphere"', "center = [-1.7, 0.35, 0]", "radius = 0.35", 'material = "green"', "",
         "[[shapes]]", 'type = "sphere"', "center = [-0.2, 0.75, 0]", "radius = 0.75", 'material = "green"', "",
         "[[shapes]]", 'type = "sphere"', "center = [1.6, 0.6, 0]", "radius = 0.6", 'material = "clear"', "",
         "[[shapes]]", 'type = "sphere"', "center = [1.6, 0.6, 0.15]", "radius = 0.25", 'material = "bubble"', ""]
    s.append(quad(-6, -4, 6, 4, 0, "floor"))
    path.write_text("\n".join(s))


if __name__ == "__main__":
    brilliant(ROOT / "data/meshes/brilliant.obj")
    gem(ROOT / "data/scenes/gem.toml")
    checker(ROOT / "data/scenes/checker_sphere.toml")
    absorbing(ROOT / "data/scenes/absorbing.toml")
