//! The one program class every formulation produces, in block form.
//!
//! ```text
//! minimise    ½ yᵀ P_y y + q_yᵀ y + Σ_k (½ x_kᵀ P_k x_k + q_kᵀ x_k)
//! subject to  E_y y + Σ_k E_k x_k = e                 (coupling equalities)
//!             b_k − (A_ky y + A_kk x_k) ∈ K_k         (each block's rows)
//! ```
//!
//! `y` are a few global variables (the twist in wrench space, the normal
//! forces on the screw path, `z` of `min_max_normal`), `x_k` the local
//! variables of block `k` (a contact's forces, or its bound multipliers),
//! and `K_k` a product of small cones over the block's rows: second-order
//! cones `{(t, u) : t ≥ ‖u‖}` and nonnegative rows. Every block touches
//! only the globals and its own locals; that is the structure the
//! interior-point method exploits, and clarabel gets the same program
//! assembled into its sparse form (`clarabel.rs`, the one place sparse
//! matrices are built).
//!
//! Points (`x`, `s`, `z`) are laid out in program order: `x` is `y` then
//! each block's locals; rows are the equalities, then each block's rows.

use crate::math::Real;

/// A cone over consecutive rows of a block.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum Cone {
    /// The second-order cone `{(t, u) : t ≥ ‖u‖}` of this dimension (≥ 2).
    Soc(usize),
    /// This many nonnegative rows.
    Nonneg(usize),
}

impl Cone {
    /// Its number of rows.
    pub(crate) fn dim(self) -> usize {
        match self {
            Cone::Soc(d) | Cone::Nonneg(d) => d,
        }
    }
}

/// Where one block's data lives in the program's arrays.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct Block {
    /// Its local variables.
    pub locals: usize,
    /// Its rows.
    pub rows: usize,
    /// Its cones: `cones[cone..cone + cones_len]` of the program.
    pub cone: usize,
    /// How many cones.
    pub cones_len: usize,
    /// Its first local in `x` (after the globals).
    pub x: usize,
    /// Its first row among the block rows (equalities not counted).
    pub row: usize,
    /// Offset of its `A_kk` (row-major, rows × locals) and `P_k` (locals²).
    pub a_local: usize,
    /// See `a_local`.
    pub p_local: usize,
}

/// A cone program in block form (see the module documentation).
///
/// Each coefficient array has a pattern beside it: an entry that was set
/// (even to zero) is part of the sparsity structure, so two programs of
/// the same structure have the same pattern whatever their values.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Program {
    /// The number of global variables.
    pub globals: usize,
    /// The number of coupling equality rows.
    pub equalities: usize,
    /// `P_y`, row-major, symmetric.
    pub p_global: Entries,
    /// `q_y`.
    pub q_global: Vec<Real>,
    /// `E_y`, row-major (equalities × globals).
    pub e_global: Entries,
    /// `e`.
    pub e_rhs: Vec<Real>,
    /// The blocks.
    pub blocks: Vec<Block>,
    /// Every block's cones, in order.
    pub cones: Vec<Cone>,
    /// Every block's `A_ky`, row-major (rows × globals), concatenated.
    pub a_global: Entries,
    /// Every block's `A_kk`.
    pub a_local: Entries,
    /// Every block's `b_k`.
    pub b: Vec<Real>,
    /// Every block's `P_k`.
    pub p_local: Entries,
    /// Every block's `q_k`.
    pub q_local: Vec<Real>,
    /// Every block's `E_k`, row-major (equalities × locals), concatenated
    /// in block order (so block `k`'s starts at `equalities · x_k`).
    pub e_local: Entries,
    /// A linear objective over all of `x` with the same constraints, whose
    /// infeasibility certificates are clean (`Σ n`): re-solved with when a
    /// quadratic objective blurs one. `None` where the objective is linear.
    pub certify: Option<Vec<Real>>,
}

/// Coefficients with their structural pattern.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Entries {
    /// The values.
    pub values: Vec<Real>,
    /// Whether each entry is part of the structure.
    pub set: Vec<bool>,
}

impl Entries {
    fn zeros(n: usize) -> Entries {
        Entries {
            values: vec![0.0; n],
            set: vec![false; n],
        }
    }

    fn grow(&mut self, n: usize) {
        self.values.resize(self.values.len() + n, 0.0);
        self.set.resize(self.set.len() + n, false);
    }

    /// Sets entry `i` (and marks it structural).
    pub(crate) fn put(&mut self, i: usize, v: Real) {
        self.values[i] = v;
        self.set[i] = true;
    }
}

impl Program {
    /// An empty program with `globals` global variables and `equalities`
    /// coupling rows.
    pub(crate) fn new(globals: usize, equalities: usize) -> Program {
        Program {
            globals,
            equalities,
            p_global: Entries::zeros(globals * globals),
            q_global: vec![0.0; globals],
            e_global: Entries::zeros(equalities * globals),
            e_rhs: vec![0.0; equalities],
            blocks: Vec::new(),
            cones: Vec::new(),
            a_global: Entries::default(),
            a_local: Entries::default(),
            b: Vec::new(),
            p_local: Entries::default(),
            q_local: Vec::new(),
            e_local: Entries::default(),
            certify: None,
        }
    }

    /// Reserves room for `blocks` more blocks of about `rows` rows and
    /// `locals` locals each (a capacity hint: programs are built every
    /// cycle of a control loop).
    pub(crate) fn reserve(&mut self, blocks: usize, rows: usize, locals: usize) {
        let g = self.globals;
        let e = self.equalities;
        self.blocks.reserve(blocks);
        self.cones.reserve(2 * blocks);
        for (entries, n) in [
            (&mut self.a_global, blocks * rows * g),
            (&mut self.a_local, blocks * rows * locals),
            (&mut self.p_local, blocks * locals * locals),
            (&mut self.e_local, blocks * locals * e),
        ] {
            entries.values.reserve(n);
            entries.set.reserve(n);
        }
        self.b.reserve(blocks * rows);
        self.q_local.reserve(blocks * locals);
    }

    /// Appends a block with `locals` local variables and rows covered by
    /// `cones` in order; its coefficients start at zero (and unset).
    pub(crate) fn push_block(&mut self, locals: usize, cones: &[Cone]) -> BlockMut<'_> {
        let rows: usize = cones.iter().map(|c| c.dim()).sum();
        let (x, row) = self
            .blocks
            .last()
            .map_or((0, 0), |b| (b.x + b.locals, b.row + b.rows));
        let block = Block {
            locals,
            rows,
            cone: self.cones.len(),
            cones_len: cones.len(),
            x,
            row,
            a_local: self.a_local.values.len(),
            p_local: self.p_local.values.len(),
        };
        self.cones.extend_from_slice(cones);
        self.a_global.grow(rows * self.globals);
        self.a_local.grow(rows * locals);
        self.b.resize(self.b.len() + rows, 0.0);
        self.p_local.grow(locals * locals);
        self.q_local.resize(self.q_local.len() + locals, 0.0);
        self.e_local.grow(self.equalities * locals);
        self.blocks.push(block);
        let k = self.blocks.len() - 1;
        BlockMut { program: self, k }
    }

    /// The number of variables: globals and every block's locals.
    pub(crate) fn variables(&self) -> usize {
        self.globals + self.blocks.last().map_or(0, |b| b.x + b.locals)
    }

    /// The number of block rows (equalities not counted).
    pub(crate) fn block_rows(&self) -> usize {
        self.blocks.last().map_or(0, |b| b.row + b.rows)
    }

    /// Whether the objective has a quadratic term.
    pub(crate) fn is_quadratic(&self) -> bool {
        self.p_global
            .values
            .iter()
            .chain(&self.p_local.values)
            .any(|v| *v != 0.0)
    }

    /// Block `k`'s cones.
    pub(crate) fn cones_of(&self, k: usize) -> &[Cone] {
        let b = &self.blocks[k];
        &self.cones[b.cone..b.cone + b.cones_len]
    }

    /// The same constraints with the linear objective [`Program::certify`]
    /// (`None` where there is none).
    pub(crate) fn linear(&self) -> Option<Program> {
        let q = self.certify.as_ref()?;
        let mut p = self.clone();
        p.certify = None;
        for e in [&mut p.p_global, &mut p.p_local] {
            e.values.fill(0.0);
            e.set.fill(false);
        }
        p.q_global.copy_from_slice(&q[..self.globals]);
        p.q_local.copy_from_slice(&q[self.globals..]);
        Some(p)
    }
}

/// Write access to one block's coefficients, by its own row and local
/// indices.
pub(crate) struct BlockMut<'a> {
    program: &'a mut Program,
    k: usize,
}

impl BlockMut<'_> {
    fn block(&self) -> Block {
        self.program.blocks[self.k]
    }

    /// `A_ky[row, global] = v`.
    pub(crate) fn a_global(&mut self, row: usize, global: usize, v: Real) {
        let (b, g) = (self.block(), self.program.globals);
        self.program.a_global.put((b.row + row) * g + global, v);
    }

    /// `A_kk[row, local] = v`.
    pub(crate) fn a_local(&mut self, row: usize, local: usize, v: Real) {
        let b = self.block();
        self.program
            .a_local
            .put(b.a_local + row * b.locals + local, v);
    }

    /// `b_k[row] = v`.
    pub(crate) fn b(&mut self, row: usize, v: Real) {
        let b = self.block();
        self.program.b[b.row + row] = v;
    }

    /// `P_k[i, j] = P_k[j, i] = v`.
    pub(crate) fn p_local(&mut self, i: usize, j: usize, v: Real) {
        let b = self.block();
        self.program.p_local.put(b.p_local + i * b.locals + j, v);
        self.program.p_local.put(b.p_local + j * b.locals + i, v);
    }

    /// `q_k[i] = v`.
    pub(crate) fn q_local(&mut self, i: usize, v: Real) {
        let b = self.block();
        self.program.q_local[b.x + i] = v;
    }

    /// `E_k[eq, local] = v`.
    pub(crate) fn e_local(&mut self, eq: usize, local: usize, v: Real) {
        let (b, m) = (self.block(), self.program.equalities);
        self.program.e_local.put(b.x * m + eq * b.locals + local, v);
    }
}

/// A primal-dual point of a program, in program order: `x` (globals, then
/// each block's locals), and per row (equalities first, then the block
/// rows) the slack `s` (zero on the equalities) and the dual `z`.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Point {
    /// The variables.
    pub x: Vec<Real>,
    /// The slacks.
    pub s: Vec<Real>,
    /// The duals.
    pub z: Vec<Real>,
}

impl Point {
    /// Block `k`'s locals.
    pub(crate) fn locals<'a>(&'a self, program: &Program, k: usize) -> &'a [Real] {
        let b = &program.blocks[k];
        let at = program.globals + b.x;
        self.x.get(at..at + b.locals).unwrap_or(&[])
    }

    /// Block `k`'s duals.
    pub(crate) fn duals<'a>(&'a self, program: &Program, k: usize) -> &'a [Real] {
        let b = &program.blocks[k];
        let at = program.equalities + b.row;
        self.z.get(at..at + b.rows).unwrap_or(&[])
    }

    /// The equalities' duals.
    pub(crate) fn equality_duals<'a>(&'a self, program: &Program) -> &'a [Real] {
        self.z.get(..program.equalities).unwrap_or(&[])
    }
}
