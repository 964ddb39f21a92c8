//! Layout of the sparse QP behind the MPC: variable and row indices, and the matrices with a
//! structural entry for every coefficient that a step can change.
//!
//! Decision vector `z = [eta_e0 .. eta_eN, v_0 .. v_{N-1}, s_1 .. s_N]` (the slacks only with
//! soft state bounds). Clarabel's form is `min 1/2 z^T P z + q^T z` subject to `A z + s = b`,
//! `s` in a product of cones:
//! - zero cone: `eta_e0 = measured` (3 rows), then for `k < N` the linearised Euler map
//!   `A_k eta_ek + B_k v_k - eta_e{k+1} = -c_k` (3 rows each);
//! - non-negative cone: `v_k <= v_max`, `-v_k <= -v_min` (6 rows per stage), and with soft
//!   bounds, for `k = 1..N`: `eta_ek - s_k <= eta_max`, `-eta_ek - s_k <= -eta_min`,
//!   `-s_k <= 0` (9 rows per stage).
//!
//! `P` and `q` never change (the cost is on the error itself); each step rewrites the
//! Jacobian entries of `A` and the right-hand side `b`.

use super::model::{A_PATTERN, B_PATTERN};
use super::settings::MpcSettings;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{NonnegativeConeT, SupportedConeT, ZeroConeT};

/// Index arithmetic of the decision vector and the constraint rows.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Layout {
    /// Horizon `N`.
    pub steps: usize,
    /// Whether slack variables and soft state rows exist.
    pub soft: bool,
}

impl Layout {
    pub fn x(&self, k: usize, i: usize) -> usize {
        3 * k + i
    }
    pub fn u(&self, k: usize, i: usize) -> usize {
        3 * (self.steps + 1) + 3 * k + i
    }
    /// Slack of stage `k` in `1..=N`.
    pub fn s(&self, k: usize, i: usize) -> usize {
        3 * (self.steps + 1) + 3 * self.steps + 3 * (k - 1) + i
    }
    pub fn n_vars(&self) -> usize {
        3 * (self.steps + 1) + 3 * self.steps + if self.soft { 3 * self.steps } else { 0 }
    }
    pub fn n_eq(&self) -> usize {
        3 + 3 * self.steps
    }
    pub fn n_rows(&self) -> usize {
        self.n_eq() + 6 * self.steps + if self.soft { 9 * self.steps } else { 0 }
    }
    /// First row of the dynamics of stage `k`.
    pub fn dyn_row(&self, k: usize) -> usize {
        3 + 3 * k
    }
}

/// Collects (row, col, value) entries, each a distinct position, and remembers where every
/// entry lands in the compressed-column arrays.
struct Triplets {
    rows: usize,
    cols: usize,
    entries: Vec<(usize, usize, f64)>,
}

impl Triplets {
    fn new(rows: usize, cols: usize) -> Self {
        Self {
            rows,
            cols,
            entries: Vec::new(),
        }
    }

    /// Adds an entry, kept even when `value` is zero; returns its id.
    fn push(&mut self, row: usize, col: usize, value: f64) -> usize {
        self.entries.push((row, col, value));
        self.entries.len() - 1
    }

    /// Builds the matrix and the map from entry id to index in `nzval`.
    fn build(self) -> (CscMatrix<f64>, Vec<usize>) {
        let mut order: Vec<usize> = (0..self.entries.len()).collect();
        order.sort_by_key(|&id| (self.entries[id].1, self.entries[id].0));
        let mut colptr = vec![0usize; self.cols + 1];
        let mut rowval = Vec::with_capacity(order.len());
        let mut nzval = Vec::with_capacity(order.len());
        let mut slot = vec![0usize; order.len()];
        for (nz, &id) in order.iter().enumerate() {
            let (row, col, value) = self.entries[id];
            colptr[col + 1] += 1;
            rowval.push(row);
            nzval.push(value);
            slot[id] = nz;
        }
        for c in 0..self.cols {
            colptr[c + 1] += colptr[c];
        }
        (
            CscMatrix::new(self.rows, self.cols, colptr, rowval, nzval),
            slot,
        )
    }
}

/// The QP data and the positions of the entries that change each step.
pub(crate) struct QpData {
    pub layout: Layout,
    /// Upper triangle of the (diagonal) Hessian.
    pub p: CscMatrix<f64>,
    pub q: Vec<f64>,
    pub a: CscMatrix<f64>,
    pub b: Vec<f64>,
    pub cones: Vec<SupportedConeT<f64>>,
    /// `nzval` index of `A_k[A_PATTERN[j]]`, per stage.
    pub a_slots: Vec<[usize; 7]>,
    /// `nzval` index of `B_k[B_PATTERN[j]]`, per stage.
    pub b_slots: Vec<[usize; 5]>,
}

impl QpData {
    /// Builds the QP for validated settings, with the Jacobians at the zero point
    /// (`A_k = I`, `B_k = Ts I`) and zero right-hand side for the dynamics.
    pub fn new(settings: &MpcSettings) -> Self {
        let n = settings.horizon_steps;
        let ts = settings.ts_s;
        let bounds = settings.state_bounds.as_ref();
        let layout = Layout {
            steps: n,
            soft: bounds.is_some(),
        };
        let nv = layout.n_vars();

        // Clarabel minimises 1/2 z^T P z, so P holds twice the paper's weights.
        let mut p_trip = Triplets::new(nv, nv);
        let mut q = vec![0.0; nv];
        for k in 0..=n {
            let w = if k < n { settings.q } else { settings.qn };
            for (i, wi) in w.iter().enumerate() {
                p_trip.push(layout.x(k, i), layout.x(k, i), 2.0 * wi);
            }
        }
        for k in 0..n {
            for i in 0..3 {
                p_trip.push(layout.u(k, i), layout.u(k, i), 2.0 * settings.qv[i]);
            }
        }
        if let Some(sb) = bounds {
            for k in 1..=n {
                for i in 0..3 {
                    p_trip.push(layout.s(k, i), layout.s(k, i), 2.0 * sb.slack_l2_weight);
                    q[layout.s(k, i)] = sb.slack_l1_weight;
                }
            }
        }
        let (p, _) = p_trip.build();

        let rows = layout.n_rows();
        let mut a_trip = Triplets::new(rows, nv);
        let mut b = vec![0.0; rows];
        let mut a_ids = Vec::with_capacity(n);
        let mut b_ids = Vec::with_capacity(n);
        for i in 0..3 {
            a_trip.push(i, layout.x(0, i), 1.0);
        }
        for k in 0..n {
            let r0 = layout.dyn_row(k);
            let mut ids_a = [0usize; 7];
            for (j, &(r, c)) in A_PATTERN.iter().enumerate() {
                let value = if r == c { 1.0 } else { 0.0 };
                ids_a[j] = a_trip.push(r0 + r, layout.x(k, c), value);
            }
            let mut ids_b = [0usize; 5];
            for (j, &(r, c)) in B_PATTERN.iter().enumerate() {
                let value = if r == c { ts } else { 0.0 };
                ids_b[j] = a_trip.push(r0 + r, layout.u(k, c), value);
            }
            for i in 0..3 {
                a_trip.push(r0 + i, layout.x(k + 1, i), -1.0);
            }
            a_ids.push(ids_a);
            b_ids.push(ids_b);
        }
        let mut row = layout.n_eq();
        for k in 0..n {
            for i in 0..3 {
                a_trip.push(row, layout.u(k, i), 1.0);
                b[row] = settings.v_max[i];
                a_trip.push(row + 1, layout.u(k, i), -1.0);
                b[row + 1] = -settings.v_min[i];
                row += 2;
            }
        }
        if let Some(sb) = bounds {
            for k in 1..=n {
                for i in 0..3 {
                    a_trip.push(row, layout.x(k, i), 1.0);
                    a_trip.push(row, layout.s(k, i), -1.0);
                    b[row] = sb.eta_e_max[i];
                    a_trip.push(row + 1, layout.x(k, i), -1.0);
                    a_trip.push(row + 1, layout.s(k, i), -1.0);
                    b[row + 1] = -sb.eta_e_min[i];
                    a_trip.push(row + 2, layout.s(k, i), -1.0);
                    row += 3;
                }
            }
        }
        debug_assert_eq!(row, rows);
        let (a, slot) = a_trip.build();
        let a_slots = a_ids.iter().map(|ids| ids.map(|id| slot[id])).collect();
        let b_slots = b_ids.iter().map(|ids| ids.map(|id| slot[id])).collect();
        let cones = vec![
            ZeroConeT(layout.n_eq()),
            NonnegativeConeT(rows - layout.n_eq()),
        ];
        Self {
            layout,
            p,
            q,
            a,
            b,
            cones,
            a_slots,
            b_slots,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matrices_are_well_formed_and_slots_point_at_their_entries() {
        let mut settings = MpcSettings {
            horizon_steps: 4,
            ..MpcSettings::default()
        };
        for soft in [true, false] {
            if !soft {
                settings.state_bounds = None;
            }
            let qp = QpData::new(&settings);
            assert!(qp.p.check_format().is_ok());
            assert!(qp.a.check_format().is_ok());
            assert_eq!(qp.a.m, qp.layout.n_rows());
            assert_eq!(qp.a.n, qp.layout.n_vars());
            // Each slot is the (row, col) its pattern says.
            for k in 0..4 {
                let r0 = qp.layout.dyn_row(k);
                for (j, &(r, c)) in A_PATTERN.iter().enumerate() {
                    let (row, col) = qp.a.index_to_coord(qp.a_slots[k][j]);
                    assert_eq!((row, col), (r0 + r, qp.layout.x(k, c)));
                }
                for (j, &(r, c)) in B_PATTERN.iter().enumerate() {
                    let (row, col) = qp.a.index_to_coord(qp.b_slots[k][j]);
                    assert_eq!((row, col), (r0 + r, qp.layout.u(k, c)));
                }
            }
        }
    }
}
