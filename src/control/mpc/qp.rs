//! Layout of the sparse QP behind the MPC: variable and row indices, and the matrices with a
//! structural entry for every coefficient that a step can change.
//!
//! Decision vector `z = [eta_e0 .. eta_eN, v_0 .. v_{N-1}, sigma]`, where `sigma` holds the
//! scaled slacks (only with soft state bounds): one per stage, or one per stage and
//! component ([`SlackGrouping`]). Clarabel's form is `min 1/2 z^T P z + q^T z` subject to
//! `A z + s = b`, `s` in a product of cones:
//! - zero cone: `eta_e0 = measured` (3 rows), then for `k < N` the linearised Euler map
//!   `A_k eta_ek + B_k v_k - eta_e{k+1} = -c_k` (3 rows each);
//! - non-negative cone: `v_k <= v_max`, `-v_k <= -v_min` (6 rows per stage), and with soft
//!   bounds, for `k = 1..N`: `eta_ek - sigma_j / S <= eta_max`, `-eta_ek - sigma_j / S <=
//!   -eta_min` (6 rows per stage, `j` the slack of that bound), then `-sigma_j <= 0` (one row
//!   per slack).
//!
//! The violation in m or rad is `sigma / S` with `S = `[`SLACK_SCALE`]; its cost
//! `l1 s + l2 s^2` becomes `(l1 / S) sigma + (l2 / S^2) sigma^2`. The scaling changes
//! neither the optimum nor the plan, only the interior-point path: unscaled, the sign row of an
//! idle slack carries a multiplier equal to `l1` (1e5), far from every other multiplier, and
//! the solver needs more iterations: at `N = 20`, 10 instead of 8 with Clarabel's default
//! settings, 12 instead of 5 with the MPC's ([`SLACK_SCALE`], BENCHMARKS.md).
//!
//! `P` and `q` never change (the cost is on the error itself); each step rewrites the
//! Jacobian entries of `A` and the right-hand side `b`.

use super::model::{A_PATTERN, B_PATTERN};
use super::settings::{MpcSettings, SlackGrouping};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{NonnegativeConeT, SupportedConeT, ZeroConeT};

/// Solver slack per unit of bound violation (per m, or per rad); see the module docs. Chosen
/// by measurement at `N = 20` with `max_step_fraction = 0.999`: with equilibration,
/// iterations fall from 10 (scale 1) to 7 (1e5) and 6 (1e6 to 1e8); without it (the default)
/// from 12 (one slack per stage) or 20 (per component) at scale 1 to 5 at 1e6.
pub(crate) const SLACK_SCALE: f64 = 1e6;

/// Index arithmetic of the decision vector and the constraint rows.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Layout {
    /// Horizon `N`.
    pub steps: usize,
    /// How slacks are shared, or `None` without soft state bounds.
    pub slack: Option<SlackGrouping>,
}

impl Layout {
    pub fn x(&self, k: usize, i: usize) -> usize {
        3 * k + i
    }
    pub fn u(&self, k: usize, i: usize) -> usize {
        3 * (self.steps + 1) + 3 * k + i
    }
    /// First slack variable.
    pub fn s0(&self) -> usize {
        3 * (self.steps + 1) + 3 * self.steps
    }
    /// The slack of the bounds on component `i` of `eta_e[k]`, `k` in `1..=N` (only with
    /// soft bounds).
    pub fn s(&self, k: usize, i: usize) -> usize {
        match self.slack {
            Some(SlackGrouping::PerComponent) => self.s0() + 3 * (k - 1) + i,
            _ => self.s0() + (k - 1),
        }
    }
    pub fn n_slacks(&self) -> usize {
        match self.slack {
            None => 0,
            Some(SlackGrouping::PerStage) => self.steps,
            Some(SlackGrouping::PerComponent) => 3 * self.steps,
        }
    }
    pub fn n_vars(&self) -> usize {
        self.s0() + self.n_slacks()
    }
    pub fn n_eq(&self) -> usize {
        3 + 3 * self.steps
    }
    pub fn n_rows(&self) -> usize {
        let soft_rows = if self.slack.is_some() {
            6 * self.steps + self.n_slacks()
        } else {
            0
        };
        self.n_eq() + 6 * self.steps + soft_rows
    }
    /// First row of the dynamics of stage `k`.
    pub fn dyn_row(&self, k: usize) -> usize {
        3 + 3 * k
    }
    /// The row of the upper bound on input component `i` of stage `k` (the lower bound is the
    /// next row).
    pub fn input_row(&self, k: usize, i: usize) -> usize {
        self.n_eq() + 6 * k + 2 * i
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
            slack: bounds.map(|b| b.slack_grouping),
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
            let s0 = layout.s0();
            for (j, qj) in q.iter_mut().enumerate().skip(s0) {
                p_trip.push(j, j, 2.0 * sb.slack_l2_weight / (SLACK_SCALE * SLACK_SCALE));
                *qj = sb.slack_l1_weight / SLACK_SCALE;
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
                assert_eq!(
                    row,
                    layout.input_row(k, i),
                    "the input bounds follow the equalities"
                );
                a_trip.push(row, layout.u(k, i), 1.0);
                b[row] = settings.v_max[i];
                a_trip.push(row + 1, layout.u(k, i), -1.0);
                b[row + 1] = -settings.v_min[i];
                row += 2;
            }
        }
        if let Some(sb) = bounds {
            let to_violation = 1.0 / SLACK_SCALE;
            for k in 1..=n {
                for i in 0..3 {
                    a_trip.push(row, layout.x(k, i), 1.0);
                    a_trip.push(row, layout.s(k, i), -to_violation);
                    b[row] = sb.eta_e_max[i];
                    a_trip.push(row + 1, layout.x(k, i), -1.0);
                    a_trip.push(row + 1, layout.s(k, i), -to_violation);
                    b[row + 1] = -sb.eta_e_min[i];
                    row += 2;
                }
            }
            for j in layout.s0()..layout.n_vars() {
                a_trip.push(row, j, -1.0);
                row += 1;
            }
        }
        assert_eq!(row, rows, "every constraint row is filled");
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

    /// `M z` for a CSC matrix (full storage).
    fn mul(m: &CscMatrix<f64>, z: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; m.m];
        for (col, zc) in z.iter().enumerate().take(m.n) {
            for nz in m.colptr[col]..m.colptr[col + 1] {
                out[m.rowval[nz]] += m.nzval[nz] * zc;
            }
        }
        out
    }

    #[test]
    fn scaled_slacks_give_the_physical_soft_bound_and_its_cost() {
        // With the slack of each bound set to a physical violation s, the soft rows must read
        // `eta_max + s - eta >= 0` and `eta - eta_min + s >= 0`, and the slack part of the
        // cost must be `l1 s + l2 s^2` summed over the slacks.
        for grouping in [SlackGrouping::PerStage, SlackGrouping::PerComponent] {
            let n = 3;
            let mut settings = MpcSettings {
                horizon_steps: n,
                ..MpcSettings::default()
            };
            let sb = settings.state_bounds.as_mut().unwrap();
            sb.slack_grouping = grouping;
            sb.slack_l1_weight = 7.0;
            sb.slack_l2_weight = 3.0;
            let sb = sb.clone();
            let qp = QpData::new(&settings);
            let layout = qp.layout;
            let n_slacks = if grouping == SlackGrouping::PerStage {
                n
            } else {
                3 * n
            };
            assert_eq!(layout.n_slacks(), n_slacks);
            let mut z = vec![0.0; layout.n_vars()];
            let eta = |k: usize, i: usize| 0.1 * k as f64 - 0.7 * i as f64 + 0.05;
            for k in 0..=n {
                for i in 0..3 {
                    z[layout.x(k, i)] = eta(k, i);
                }
            }
            let violation = |j: usize| 0.02 * (j + 1) as f64;
            for j in 0..n_slacks {
                z[layout.s0() + j] = violation(j) * SLACK_SCALE;
            }
            let az = mul(&qp.a, &z);
            let pz = mul(&qp.p, &z); // P holds only a diagonal: triangle = full
            let cost: f64 = (layout.s0()..layout.n_vars())
                .map(|j| 0.5 * z[j] * pz[j] + qp.q[j] * z[j])
                .sum();
            let truth: f64 = (0..n_slacks)
                .map(|j| {
                    sb.slack_l1_weight * violation(j) + sb.slack_l2_weight * violation(j).powi(2)
                })
                .sum();
            assert!(
                (cost - truth).abs() < 1e-12 * truth.max(1.0),
                "{cost} vs {truth}"
            );
            let mut row = layout.n_eq() + 6 * n;
            for k in 1..=n {
                for i in 0..3 {
                    let j = if grouping == SlackGrouping::PerStage {
                        k - 1
                    } else {
                        3 * (k - 1) + i
                    };
                    let s = violation(j);
                    let upper = qp.b[row] - az[row];
                    let lower = qp.b[row + 1] - az[row + 1];
                    assert!((upper - (sb.eta_e_max[i] + s - eta(k, i))).abs() < 1e-12);
                    assert!((lower - (eta(k, i) - sb.eta_e_min[i] + s)).abs() < 1e-12);
                    row += 2;
                }
            }
            for j in 0..n_slacks {
                assert!((qp.b[row] - az[row] - z[layout.s0() + j]).abs() < 1e-9);
                row += 1;
            }
            assert_eq!(row, layout.n_rows());
        }
    }
}
