"""A block-structured NLP and its exact derivatives, assembled from small blocks.

A collocation NLP has the form

    minimise   a.w + c.Phi(w)
    subject to lbg <= A w + B Phi(w) <= ubg,   lbx <= w <= ubx,

where ``Phi`` stacks the outputs of a few *block* functions (the dynamics at one
collocation point, the final conditions), each applied to many instances, every instance
reading its inputs straight from ``w``, and ``A``, ``B`` are constant sparse matrices (the
collocation, continuity and periodicity equations are linear). Its derivatives are then
exactly:

    jac g  = A + B blockdiag(J_m) P,      hess L = sum_m P_m.T H_m(omega_m) P_m,
    omega  = lam_f c + B.T lam_g,

with ``J_m`` and ``H_m`` the Jacobian of one block instance and the Hessian of
``omega_m . out_m``, each a small SX function, evaluated for all instances at once with
``Function.map`` and scattered into the NLP's sparsity by a constant matrix. That is what
:func:`structured_functions` hands to IPOPT (its ``jac_g`` and ``hess_lag`` options): no
derivative of the NLP graph is formed, so building costs milliseconds and every
evaluation is one pass over small compiled-once SX functions.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.sparse as sp

__all__ = ["Block", "BlockNLP"]


@dataclass(frozen=True)
class Block:
    """``fn(p, v) -> out`` (SX, dense column vectors) applied to ``M`` instances: instance m
    takes the numbers ``params[:, m]`` and the NLP variables ``w[index[:, m]]`` (distinct)."""
    name: str
    fn: ca.Function
    params: np.ndarray
    index: np.ndarray

    @property
    def M(self) -> int:
        return self.index.shape[1]

    @property
    def n_in(self) -> int:
        return self.index.shape[0]

    @property
    def n_out(self) -> int:
        return self.fn.size1_out(0)


def _dm(A) -> ca.DM:
    """A scipy sparse matrix as a CasADi DM with the same sparsity."""
    A = sp.csc_matrix(A)
    A.sort_indices()
    return ca.DM(ca.Sparsity(A.shape[0], A.shape[1], A.indptr.tolist(), A.indices.tolist()),
                 A.data.tolist())


def _ranges(starts: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """Concatenation of ``arange(s, s + n)`` for every (s, n), vectorised."""
    total = int(counts.sum())
    if total == 0:
        return np.zeros(0, dtype=int)
    offsets = np.repeat(np.cumsum(counts) - counts, counts)
    return np.repeat(starts, counts) + np.arange(total) - offsets


class BlockNLP:
    """The NLP above: ``n_w`` variables, ``blocks``, constant ``A`` (ng x nw), ``B`` (ng x nPhi),
    objective weights ``c`` (nPhi) and ``a`` (nw)."""

    def __init__(self, n_w: int, blocks: list[Block], A, B, c, a):
        self.n_w, self.blocks = int(n_w), list(blocks)
        self.offsets = np.cumsum([0] + [b.n_out * b.M for b in self.blocks])
        self.n_phi = int(self.offsets[-1])
        self.A, self.B = sp.csr_matrix(A), sp.csr_matrix(B)
        self.c, self.a = np.asarray(c, float), np.asarray(a, float)
        self.ng = self.A.shape[0]
        assert self.A.shape == (self.ng, self.n_w) and self.B.shape == (self.ng, self.n_phi)
        assert self.c.shape == (self.n_phi,) and self.a.shape == (self.n_w,)
        for b in self.blocks:
            for m in range(b.M):
                assert len(set(b.index[:, m])) == b.n_in, f"block {b.name}: repeated input"

    # -- values ------------------------------------------------------------------------
    def _mapped(self, fns, W, extra=None):
        """Outputs of ``fns[b]`` over every instance of every block, each vectorised."""
        outs = []
        for k, (b, fn) in enumerate(zip(self.blocks, fns)):
            V = ca.reshape(W[b.index.reshape(-1, order="F").tolist()], b.n_in, b.M)
            args = [ca.DM(b.params), V] + ([extra[k]] if extra is not None else [])
            res = fn.map(b.M)(*args)
            outs.append([ca.vec(r) for r in (res if isinstance(res, (list, tuple)) else [res])])
        return [ca.vertcat(*parts) for parts in zip(*outs)] if outs else None

    def expressions(self, W: ca.MX):
        """``(f, g)`` as MX expressions of the variables ``W``."""
        Phi = self._mapped([b.fn for b in self.blocks], W)
        Phi = Phi[0] if Phi else ca.MX(0, 1)
        f = ca.dot(ca.DM(self.a), W) + ca.dot(ca.DM(self.c), Phi)
        g = ca.mtimes(_dm(self.A), W) + ca.mtimes(_dm(self.B), Phi)
        return f, g

    # -- derivative structure ------------------------------------------------------------
    def _block_derivatives(self):
        """Per block: value+Jacobian function, Hessian function, and their local patterns."""
        out = []
        for b in self.blocks:
            p = ca.SX.sym("p", b.fn.size1_in(0))
            v = ca.SX.sym("v", b.n_in)
            w = ca.SX.sym("omega", b.n_out)
            y = b.fn(p, v)
            J = ca.jacobian(y, v)
            H = ca.triu(ca.hessian(ca.dot(w, y), v)[0])
            fj = ca.Function(f"{b.name}_jac", [p, v], [y, ca.vertcat(*J.nonzeros()) if J.nnz() else ca.SX(0, 1)])
            fh = ca.Function(f"{b.name}_hess", [p, v, w], [ca.vertcat(*H.nonzeros()) if H.nnz() else ca.SX(0, 1)])
            out.append((fj, J.sparsity().get_triplet(), fh, H.sparsity().get_triplet()))
        return out

    def _jacobian_pattern(self, local):
        """Pattern of jac g (CSC), and ``(a_nz, Q)`` with ``nz = a_nz + Q @ sources``."""
        phi_rows, w_cols, sources, n_src = [], [], [], 0
        for k, (b, (_, (r, c), _, _)) in enumerate(zip(self.blocks, local)):
            r, c = np.asarray(r, int), np.asarray(c, int)
            m = np.arange(b.M)
            phi_rows.append((self.offsets[k] + m[:, None] * b.n_out + r[None, :]).ravel())
            w_cols.append(b.index[c[:, None], m[None, :]].T.ravel())
            sources.append(n_src + np.arange(b.M * len(r)))
            n_src += b.M * len(r)
        phi_rows = np.concatenate(phi_rows) if phi_rows else np.zeros(0, int)
        w_cols = np.concatenate(w_cols) if w_cols else np.zeros(0, int)
        sources = np.concatenate(sources) if sources else np.zeros(0, int)
        order = np.argsort(phi_rows, kind="stable")
        phi_rows, w_cols, sources = phi_rows[order], w_cols[order], sources[order]
        counts = np.bincount(phi_rows, minlength=self.n_phi)
        starts = np.cumsum(counts) - counts
        Bc = self.B.tocoo()
        n = counts[Bc.col]
        pos = _ranges(starts[Bc.col], n)
        g_nl, w_nl, s_nl, coef = np.repeat(Bc.row, n), w_cols[pos], sources[pos], np.repeat(Bc.data, n)
        Ac = self.A.tocoo()
        keys = np.concatenate([w_nl * self.ng + g_nl, Ac.col.astype(np.int64) * self.ng + Ac.row])
        uniq, inv = np.unique(keys, return_inverse=True)
        nnz = len(uniq)
        Q = sp.csr_matrix((coef, (inv[:len(g_nl)], s_nl)), shape=(nnz, n_src))
        a_nz = np.bincount(inv[len(g_nl):], weights=Ac.data, minlength=nnz)
        cols, rows = uniq // self.ng, uniq % self.ng
        colind = np.searchsorted(cols, np.arange(self.n_w + 1))
        pattern = ca.Sparsity(self.ng, self.n_w, colind.tolist(), rows.tolist())
        return pattern, a_nz, Q

    def _hessian_pattern(self, local):
        """Pattern of the upper triangle of hess L (CSC) and Q with ``nz = Q @ sources``."""
        keys, srcs, n_src = [], [], 0
        for b, (_, _, _, (r, c)) in zip(self.blocks, local):
            r, c = np.asarray(r, int), np.asarray(c, int)
            wr, wc = b.index[r, :].T.ravel(), b.index[c, :].T.ravel()
            lo, hi = np.minimum(wr, wc), np.maximum(wr, wc)
            keys.append(hi.astype(np.int64) * self.n_w + lo)
            srcs.append(n_src + np.arange(b.M * len(r)))
            n_src += b.M * len(r)
        keys = np.concatenate(keys) if keys else np.zeros(0, np.int64)
        srcs = np.concatenate(srcs) if srcs else np.zeros(0, int)
        uniq, inv = np.unique(keys, return_inverse=True)
        Q = sp.csr_matrix((np.ones(len(keys)), (inv, srcs)), shape=(len(uniq), n_src))
        cols, rows = uniq // self.n_w, uniq % self.n_w
        colind = np.searchsorted(cols, np.arange(self.n_w + 1))
        return ca.Sparsity(self.n_w, self.n_w, colind.tolist(), rows.tolist()), Q

    def functions(self, structured: bool = True) -> tuple[dict, dict]:
        """``(nlp, options)`` for ``casadi.nlpsol``: the NLP as MX, and (``structured``) the
        ``jac_g`` and ``hess_lag`` functions assembled from the blocks' derivatives."""
        W = ca.MX.sym("w", self.n_w)
        f, g = self.expressions(W)
        nlp = {"x": W, "f": f, "g": g}
        if not structured:
            return nlp, {}
        local = self._block_derivatives()
        P = ca.MX.sym("p", 0)
        # Jacobian of the constraints
        pattern, a_nz, Q = self._jacobian_pattern(local)
        res = self._mapped([fj for fj, *_ in local], W)
        Phi, src = (res[0], res[1]) if res else (ca.MX(0, 1), ca.MX(0, 1))
        g_val = ca.mtimes(_dm(self.A), W) + ca.mtimes(_dm(self.B), Phi)
        J_nz = ca.DM(a_nz) + ca.mtimes(_dm(Q), src) if Q.shape[1] else ca.DM(a_nz)
        jac_g = ca.Function("nlp_jac_g", [W, P], [g_val, ca.sparsity_cast(J_nz, pattern)],
                            ["x", "p"], ["g", "jac_g_x"])
        # Hessian of the Lagrangian (upper triangle)
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", self.ng)
        omega = lam_f * ca.DM(self.c) + ca.mtimes(_dm(self.B.T), lam_g)
        omegas = [ca.reshape(omega[int(self.offsets[k]):int(self.offsets[k + 1])], b.n_out, b.M)
                  for k, b in enumerate(self.blocks)]
        h_pattern, QH = self._hessian_pattern(local)
        res = self._mapped([fh for *_, fh, _ in local], W, omegas)
        H_nz = ca.mtimes(_dm(QH), res[0]) if QH.shape[1] else ca.MX(0, 1)
        hess = ca.Function("nlp_hess_l", [W, P, lam_f, lam_g],
                           [ca.sparsity_cast(H_nz, h_pattern) if QH.shape[1] else ca.MX(h_pattern)],
                           ["x", "p", "lam_f", "lam_g"], ["hess_gamma_x_x"])
        return nlp, {"jac_g": jac_g, "hess_lag": hess}
