"""Named, ordered groups of real numbers: the structs shared by derive, generated C and verify.

A Layout is a list of fields (name, shape). Matrices are stored row-major, as in C and as in
the JSON of `vtolgen eval`; CasADi is column-major, so to_sx/from_sx transpose.
"""
from dataclasses import dataclass

import casadi as ca
import numpy as np


@dataclass(frozen=True)
class Field:
    name: str
    shape: tuple  # () scalar, (k,) vector, (r, c) matrix
    doc: str = ""

    @property
    def size(self):
        return int(np.prod(self.shape)) if self.shape else 1


class Layout:
    def __init__(self, name, fields, doc=""):
        self.name, self.fields, self.doc = name, list(fields), doc
        self.offsets, off = {}, 0
        for f in self.fields:
            self.offsets[f.name] = off
            off += f.size
        self.size = off
        self.by_name = {f.name: f for f in self.fields}

    def sym(self, prefix=None):
        """One flat SX symbol and the dict of field views (matrices as 3x3 SX)."""
        flat = ca.SX.sym(prefix or self.name, self.size)
        return flat, self.unflatten_sx(flat)

    def unflatten_sx(self, flat):
        out = {}
        for f in self.fields:
            o = self.offsets[f.name]
            chunk = flat[o:o + f.size]
            if len(f.shape) == 2:
                chunk = ca.reshape(chunk, f.shape[1], f.shape[0]).T  # row-major
            elif not f.shape:
                chunk = chunk[0]
            out[f.name] = chunk
        return out

    def flatten_sx(self, values):
        parts = []
        for f in self.fields:
            v = ca.SX(values[f.name])
            if len(f.shape) == 2:
                v = ca.reshape(v.T, f.size, 1)
            parts.append(ca.reshape(v, f.size, 1))
        return ca.vertcat(*parts)

    def pack(self, values):
        """dict of array-likes -> flat float64 vector (row-major matrices)."""
        out = np.empty(self.size)
        for f in self.fields:
            a = np.asarray(values[f.name], dtype=float)
            if a.shape != tuple(f.shape):
                raise ValueError(f"{self.name}.{f.name}: expected shape {f.shape}, got {a.shape}")
            o = self.offsets[f.name]
            out[o:o + f.size] = a.reshape(-1)
        return out

    def unpack(self, flat):
        flat = np.asarray(flat, dtype=float).reshape(-1)
        return {f.name: flat[self.offsets[f.name]:self.offsets[f.name] + f.size].reshape(f.shape)
                if f.shape else float(flat[self.offsets[f.name]]) for f in self.fields}
