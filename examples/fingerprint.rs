//! The Rust before/after check of the crate's results: FNV-1a hashes over the f64 bits of
//! the outputs of the λ-circulant products (complex and real, every `Op`, batches), solves
//! and eigenvalues, the Toeplitz products and every solve method (complex and real), and
//! ParaDiag's products and preconditioner applications, one line per case group. A change
//! that is meant to leave every result bit-identical (a refactoring) leaves every line
//! unchanged: run it before and after and `diff` the outputs.
//!
//! `cargo run --release --example fingerprint > after.txt` (add `-- --cases` for one line
//! per case). An error is hashed by its variant (`Error::NonFinite`, …), not its message, so
//! that rewording a message (e.g. one naming a renamed function) leaves the hashes alone.

use lambdacirc::paradiag::{AllAtOnce, DiagonalPreconditioner};
use lambdacirc::toeplitz::{Method, Preconditioner, Toeplitz, ToeplitzSolveOptions};
use lambdacirc::{Complex64 as C, LambdaCirculant, Op};

/// FNV-1a over 64-bit words.
#[derive(Clone, Copy)]
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
    fn word(&mut self, w: u64) {
        for b in w.to_le_bytes() {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }
    fn reals(&mut self, v: &[f64]) {
        self.word(v.len() as u64);
        v.iter().for_each(|x| self.word(x.to_bits()));
    }
    fn complex(&mut self, v: &[C]) {
        self.word(v.len() as u64);
        v.iter().for_each(|z| {
            self.word(z.re.to_bits());
            self.word(z.im.to_bits());
        });
    }
    fn text(&mut self, s: &str) {
        s.bytes().for_each(|b| self.word(u64::from(b)));
    }
    /// An error, by its variant's name.
    fn error(&mut self, e: &lambdacirc::Error) {
        let d = format!("{e:?}");
        let end = d.find(|c: char| !c.is_alphanumeric()).unwrap_or(d.len());
        self.text("Err:");
        self.text(&d[..end]);
    }
}

/// The groups' hashes, and the cases' when asked.
struct Report {
    cases: bool,
    group: Option<(String, Fnv, usize)>,
}

impl Report {
    fn group(&mut self, name: &str) {
        self.flush();
        self.group = Some((name.to_string(), Fnv::new(), 0));
    }
    fn flush(&mut self) {
        if let Some((name, h, n)) = self.group.take() {
            println!("{name:<28} {n:>5} cases  {:016x}", h.0);
        }
    }
    /// One case's hash into the group.
    fn case(&mut self, label: &str, h: Fnv) {
        if self.cases {
            println!("  {label:<60} {:016x}", h.0);
        }
        let g = self.group.as_mut().expect("a group");
        g.1.word(h.0);
        g.2 += 1;
    }
    fn complex(&mut self, label: &str, r: lambdacirc::Result<Vec<C>>) {
        let mut h = Fnv::new();
        match r {
            Ok(v) => h.complex(&v),
            Err(e) => h.error(&e),
        }
        self.case(label, h);
    }
    fn reals(&mut self, label: &str, r: lambdacirc::Result<Vec<f64>>) {
        let mut h = Fnv::new();
        match r {
            Ok(v) => h.reals(&v),
            Err(e) => h.error(&e),
        }
        self.case(label, h);
    }
}

/// A deterministic pseudo-random sequence in [−1, 1) (a 64-bit LCG).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((self.0 >> 11) as f64) / ((1u64 << 53) as f64) * 2.0 - 1.0
    }
    fn reals(&mut self, n: usize) -> Vec<f64> {
        (0..n).map(|_| self.next()).collect()
    }
    fn complex(&mut self, n: usize) -> Vec<C> {
        (0..n).map(|_| C::new(self.next(), self.next())).collect()
    }
}

const OPS: [(Op, &str); 3] = [(Op::Plain, "N"), (Op::Transpose, "T"), (Op::Adjoint, "H")];

fn lambdas() -> Vec<(C, &'static str)> {
    vec![
        (C::new(1.0, 0.0), "1"),
        (C::new(-1.0, 0.0), "-1"),
        (C::new(0.0, 1.0), "i"),
        (C::new(1e-8, 0.0), "1e-8"),
        (C::new(1e8, 0.0), "1e8"),
        (C::new(0.0, 0.0), "0"),
        (C::new(1e-300, 0.0), "1e-300"),
        (C::new(0.3, 0.4), "0.3+0.4i"),
    ]
}

const SIZES: [usize; 10] = [1, 2, 3, 7, 64, 97, 1000, 4096, 65536, 1 << 18];

fn circulants(rep: &mut Report) {
    for &n in &SIZES {
        let mut g = Lcg(n as u64);
        // A real first row (so the real products apply for real λ) and a complex one.
        let real_row: Vec<C> = g.reals(n).into_iter().map(|v| C::new(v, 0.0)).collect();
        let complex_row = g.complex(n);
        let x = g.complex(n);
        let xr = g.reals(n);
        let batch = g.complex(3 * n);
        let batch_r = g.reals(3 * n);
        rep.group(&format!("circulant N={n}"));
        for (lambda, lname) in lambdas() {
            for (row, rname) in [(&real_row, "real row"), (&complex_row, "complex row")] {
                let label = format!("{rname} λ={lname}");
                let phi = match LambdaCirculant::new(row.clone(), lambda) {
                    Ok(p) => p,
                    Err(e) => {
                        rep.complex(&format!("{label} new"), Err(e));
                        continue;
                    }
                };
                rep.complex(
                    &format!("{label} eigenvalues"),
                    Ok(phi.eigenvalues().to_vec()),
                );
                for (op, oname) in OPS {
                    rep.complex(&format!("{label} apply {oname}"), phi.apply(&x, op));
                    rep.reals(&format!("{label} apply_real {oname}"), phi.apply(&xr, op));
                    if n <= 4096 {
                        rep.complex(&format!("{label} batch {oname}"), phi.apply(&batch, op));
                        rep.reals(
                            &format!("{label} batch_real {oname}"),
                            phi.apply(&batch_r, op),
                        );
                    }
                    // The caller-scratch forms.
                    let mut y = vec![C::new(0.0, 0.0); n];
                    let mut s = vec![C::new(0.0, 0.0); phi.scratch_len::<C>().unwrap()];
                    let r = phi.apply_with_scratch(&x, &mut y, &mut s, op).map(|()| y);
                    rep.complex(&format!("{label} apply_with_scratch {oname}"), r);
                    let r = phi.scratch_len::<f64>().and_then(|len| {
                        let mut y = vec![0.0; n];
                        let mut s = vec![C::new(0.0, 0.0); len];
                        phi.apply_with_scratch(&xr, &mut y, &mut s, op).map(|()| y)
                    });
                    rep.reals(&format!("{label} apply_real_with_scratch {oname}"), r);
                }
                rep.complex(&format!("{label} solve"), phi.solve(&x));
                if n <= 4096 {
                    rep.complex(
                        &format!("{label} solve_batch"),
                        phi.solve_batch(&batch, Default::default()),
                    );
                }
            }
        }
    }
}

/// The Toeplitz matrices of the check: nonsymmetric real, Hermitian positive definite
/// (real and complex), lower triangular, general complex.
fn toeplitzes(n: usize) -> Vec<(&'static str, Toeplitz)> {
    let mut g = Lcg(1000 + n as u64);
    let re = |v: Vec<f64>| -> Vec<C> { v.into_iter().map(|x| C::new(x, 0.0)).collect() };
    let decay = |v: &mut [C]| {
        for (k, z) in v.iter_mut().enumerate() {
            *z /= (1 + k * k) as f64;
        }
    };
    let mut out = Vec::new();
    let mut c = re(g.reals(n));
    let mut r = re(g.reals(n));
    decay(&mut c);
    decay(&mut r);
    c[0] = C::new(3.0, 0.0);
    r[0] = c[0];
    out.push(("real", Toeplitz::new(c.clone(), r.clone()).unwrap()));
    let mut h = re(g.reals(n));
    decay(&mut h);
    h[0] = C::new(4.0, 0.0);
    out.push(("real spd", Toeplitz::hermitian(h).unwrap()));
    let mut hc = g.complex(n);
    decay(&mut hc);
    hc[0] = C::new(4.0, 0.0);
    out.push(("complex hpd", Toeplitz::hermitian(hc).unwrap()));
    let mut zero = vec![C::new(0.0, 0.0); n];
    zero[0] = c[0];
    out.push(("lower", Toeplitz::new(c.clone(), zero).unwrap()));
    let mut cc = g.complex(n);
    let mut rc = g.complex(n);
    decay(&mut cc);
    decay(&mut rc);
    cc[0] = C::new(3.0, 1.0);
    rc[0] = cc[0];
    out.push(("complex", Toeplitz::new(cc, rc).unwrap()));
    out
}

fn toeplitz(rep: &mut Report) {
    let methods = [
        (Method::Auto, "auto"),
        (Method::Cg, "cg"),
        (Method::Gmres, "gmres"),
        (Method::Triangular, "triangular"),
        (Method::Levinson, "levinson"),
    ];
    let preconds = [
        (Preconditioner::None, "none"),
        (Preconditioner::Strang, "strang"),
        (Preconditioner::Optimal, "optimal"),
    ];
    for n in [1usize, 2, 7, 64, 97, 1000, 4096] {
        rep.group(&format!("toeplitz N={n}"));
        let mut g = Lcg(2000 + n as u64);
        let x = g.complex(n);
        let xr = g.reals(n);
        let batch = g.complex(2 * n);
        for (tname, t) in toeplitzes(n) {
            for (op, oname) in OPS {
                rep.complex(&format!("{tname} apply {oname}"), t.apply(&x, op));
                rep.complex(&format!("{tname} batch {oname}"), t.apply(&batch, op));
                rep.reals(&format!("{tname} apply_real {oname}"), t.apply(&xr, op));
            }
            for (method, mname) in methods {
                for (pc, pname) in &preconds {
                    let opts = ToeplitzSolveOptions {
                        method,
                        preconditioner: pc.clone(),
                        ..Default::default()
                    };
                    let label = format!("{tname} solve {mname} {pname}");
                    let info = |i: &lambdacirc::toeplitz::SolveInfo| {
                        format!(
                            "{:?} {} {:016x} {}",
                            i.method,
                            i.iterations,
                            i.residual.to_bits(),
                            i.converged
                        )
                    };
                    let mut h = Fnv::new();
                    match t.solve_info(&x, &opts) {
                        Ok((v, i)) => {
                            h.complex(&v);
                            h.text(&info(&i));
                        }
                        Err(e) => h.error(&e),
                    }
                    rep.case(&label, h);
                    let mut h = Fnv::new();
                    match t.solve_info(&xr, &opts) {
                        Ok((v, i)) => {
                            h.reals(&v);
                            h.text(&info(&i));
                        }
                        Err(e) => h.error(&e),
                    }
                    rep.case(&format!("{label} real"), h);
                }
            }
            // The converged-or-error forms.
            let opts = ToeplitzSolveOptions::default();
            rep.complex(&format!("{tname} solve"), t.solve(&x, &opts));
            rep.reals(&format!("{tname} solve_real"), t.solve(&xr, &opts));
        }
    }
}

fn paradiag(rep: &mut Report) {
    rep.group("paradiag");
    for (n_t, n_x) in [(1usize, 1usize), (4, 3), (16, 33), (64, 100), (100, 7)] {
        let mut g = Lcg(3000 + (n_t * 1000 + n_x) as u64);
        let dt = 0.1;
        // Backward Euler and Crank–Nicolson-like two-term schemes on diagonal A_j.
        let mut c0 = vec![C::new(0.0, 0.0); n_t];
        let mut c1 = vec![C::new(0.0, 0.0); n_t];
        c0[0] = C::new(1.0, 0.0);
        if n_t > 1 {
            c0[1] = C::new(-1.0, 0.0);
            c1[1] = C::new(0.5 * dt, 0.0);
        }
        c1[0] = C::new(0.5 * dt, 0.0);
        let a0 = vec![C::new(1.0, 0.0); n_x];
        let a1: Vec<C> = (0..n_x)
            .map(|i| C::new(1.0 + i as f64, 0.1 * g.next()))
            .collect();
        let columns = vec![c0, c1];
        let diagonals = vec![a0, a1];
        let u = g.complex(n_t * n_x);
        let label = format!("N_t={n_t} N_x={n_x}");
        match AllAtOnce::new(&columns, &diagonals) {
            Ok(k) => rep.complex(&format!("{label} K u"), k.apply(&u)),
            Err(e) => rep.complex(&format!("{label} K"), Err(e)),
        }
        rep.complex(
            &format!("{label} time_products"),
            lambdacirc::paradiag::time_products(&columns, &u, n_x)
                .map(|v| v.into_iter().flatten().collect()),
        );
        for alpha in [C::new(1e-2, 0.0), C::new(1e-4, 0.0), C::new(0.5, 0.5)] {
            let r =
                DiagonalPreconditioner::new(&columns, &diagonals, alpha).and_then(|p| p.solve(&u));
            rep.complex(&format!("{label} P_α⁻¹ α={alpha}"), r);
        }
    }
}

fn main() {
    let cases = std::env::args().any(|a| a == "--cases");
    let mut rep = Report { cases, group: None };
    circulants(&mut rep);
    toeplitz(&mut rep);
    paradiag(&mut rep);
    rep.flush();
}
