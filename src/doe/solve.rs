//! Every real solution of two polynomial equations of degree ≤ 2 in two
//! unknowns, f(x, y) = 0, g(x, y) = 0.
//!
//! Method: write f = a₁(x)y² + b₁(x)y + c₁(x) (likewise g), eliminate y with
//! the Sylvester resultant Res_y(f, g)(x), a polynomial of degree ≤ 4 in x
//! (Cox, Little & O'Shea, *Ideals, Varieties, and Algorithms*, §3.6); its real
//! roots (companion-matrix eigenvalues, Newton-polished) give x, the common
//! roots in y give y, and each pair is polished by Newton's method on (f, g).
//! A dense grid of Newton starts is run as a cross-check; solutions are
//! de-duplicated.

use super::model::Term;
use nalgebra::DMatrix;

/// A bivariate polynomial Σ c·x^i y^j, as (i, j, c).
#[derive(Debug, Clone, PartialEq)]
pub struct Poly2 {
    /// Monomials (power of x, power of y, coefficient).
    pub monomials: Vec<(u8, u8, f64)>,
}

impl Poly2 {
    /// From model terms over two variables and their coefficients, minus a
    /// constant `rhs` (so the equation is model(x, y) − rhs = 0).
    pub fn from_terms(terms: &[Term], coef: &[f64], rhs: f64) -> Self {
        let mut m: Vec<(u8, u8, f64)> = terms
            .iter()
            .zip(coef)
            .map(|(t, &c)| (t.powers[0], t.powers[1], c))
            .collect();
        m.push((0, 0, -rhs));
        Poly2 { monomials: m }
    }
    /// Value at (x, y).
    pub fn eval(&self, x: f64, y: f64) -> f64 {
        self.monomials
            .iter()
            .map(|&(i, j, c)| c * x.powi(i as i32) * y.powi(j as i32))
            .sum()
    }
    /// Gradient (∂/∂x, ∂/∂y).
    pub fn grad(&self, x: f64, y: f64) -> (f64, f64) {
        let mut g = (0.0, 0.0);
        for &(i, j, c) in &self.monomials {
            if i > 0 {
                g.0 += c * i as f64 * x.powi(i as i32 - 1) * y.powi(j as i32);
            }
            if j > 0 {
                g.1 += c * j as f64 * x.powi(i as i32) * y.powi(j as i32 - 1);
            }
        }
        g
    }
    fn degree_y(&self) -> usize {
        self.monomials
            .iter()
            .filter(|m| m.2 != 0.0)
            .map(|m| m.1 as usize)
            .max()
            .unwrap_or(0)
    }
    /// Coefficient of y^j as a polynomial in x (ascending powers).
    fn coeff_y(&self, j: usize) -> Vec<f64> {
        let mut v = vec![0.0; 5];
        for &(a, b, c) in &self.monomials {
            if b as usize == j {
                v[a as usize] += c;
            }
        }
        v
    }
}

type UPoly = Vec<f64>;

fn pmul(a: &UPoly, b: &UPoly) -> UPoly {
    let mut r = vec![0.0; a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            r[i + j] += x * y;
        }
    }
    r
}

fn padd(a: &UPoly, b: &UPoly, s: f64) -> UPoly {
    let n = a.len().max(b.len());
    (0..n)
        .map(|i| a.get(i).copied().unwrap_or(0.0) + s * b.get(i).copied().unwrap_or(0.0))
        .collect()
}

fn det(m: &[Vec<UPoly>]) -> UPoly {
    let n = m.len();
    if n == 1 {
        return m[0][0].clone();
    }
    let mut acc = vec![0.0];
    for c in 0..n {
        if m[0][c].iter().all(|&v| v == 0.0) {
            continue;
        }
        let minor: Vec<Vec<UPoly>> = m[1..]
            .iter()
            .map(|row| {
                row.iter()
                    .enumerate()
                    .filter(|(j, _)| *j != c)
                    .map(|(_, v)| v.clone())
                    .collect()
            })
            .collect();
        let term = pmul(&m[0][c], &det(&minor));
        acc = padd(&acc, &term, if c % 2 == 0 { 1.0 } else { -1.0 });
    }
    acc
}

/// Sylvester resultant Res_y(f, g) as a polynomial in x (ascending powers).
fn resultant_y(f: &Poly2, g: &Poly2) -> UPoly {
    let (m, n) = (f.degree_y(), g.degree_y());
    let size = m + n;
    if size == 0 {
        return vec![0.0];
    }
    let fc: Vec<UPoly> = (0..=m).rev().map(|j| f.coeff_y(j)).collect();
    let gc: Vec<UPoly> = (0..=n).rev().map(|j| g.coeff_y(j)).collect();
    let zero = vec![0.0];
    let mut s = vec![vec![zero.clone(); size]; size];
    for r in 0..n {
        for (k, c) in fc.iter().enumerate() {
            s[r][r + k] = c.clone();
        }
    }
    for r in 0..m {
        for (k, c) in gc.iter().enumerate() {
            s[n + r][r + k] = c.clone();
        }
    }
    det(&s)
}

fn peval(p: &UPoly, x: f64) -> f64 {
    p.iter().rev().fold(0.0, |a, &c| a * x + c)
}

/// Real roots of a univariate polynomial (ascending coefficients), by the
/// eigenvalues of the companion matrix, then Newton-polished.
pub fn real_roots(p: &[f64]) -> Vec<f64> {
    let scale = p.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if scale == 0.0 {
        return vec![];
    }
    let mut deg = p.len() - 1;
    while deg > 0 && p[deg].abs() <= 1e-12 * scale {
        deg -= 1;
    }
    if deg == 0 {
        return vec![];
    }
    let lead = p[deg];
    let mut c = DMatrix::zeros(deg, deg);
    for i in 1..deg {
        c[(i, i - 1)] = 1.0;
    }
    for i in 0..deg {
        c[(i, deg - 1)] = -p[i] / lead;
    }
    let pp: UPoly = p[..=deg].to_vec();
    let dp: UPoly = (1..=deg).map(|i| i as f64 * pp[i]).collect();
    let mut roots: Vec<f64> = c
        .complex_eigenvalues()
        .iter()
        .filter(|z| z.im.abs() <= 1e-6 * (1.0 + z.re.abs()))
        .map(|z| {
            let mut x = z.re;
            for _ in 0..50 {
                let d = peval(&dp, x);
                if d == 0.0 {
                    break;
                }
                let step = peval(&pp, x) / d;
                x -= step;
                if step.abs() < 1e-15 * (1.0 + x.abs()) {
                    break;
                }
            }
            x
        })
        .collect();
    roots.sort_by(|a, b| a.total_cmp(b));
    roots.dedup_by(|a, b| (*a - *b).abs() < 1e-9 * (1.0 + a.abs()));
    roots
}

/// Newton's method on (f, g) = 0 from (x, y); returns the converged point.
pub fn newton2(f: &Poly2, g: &Poly2, mut x: f64, mut y: f64) -> Option<(f64, f64)> {
    for _ in 0..100 {
        let (fv, gv) = (f.eval(x, y), g.eval(x, y));
        let (fx, fy) = f.grad(x, y);
        let (gx, gy) = g.grad(x, y);
        let d = fx * gy - fy * gx;
        if d == 0.0 || !d.is_finite() {
            return None;
        }
        let dx = (fv * gy - fy * gv) / d;
        let dy = (fx * gv - fv * gx) / d;
        x -= dx;
        y -= dy;
        if !x.is_finite() || !y.is_finite() || x.abs() > 1e8 || y.abs() > 1e8 {
            return None;
        }
        if dx.abs() + dy.abs() < 1e-14 * (1.0 + x.abs() + y.abs()) {
            break;
        }
    }
    Some((x, y))
}

/// Result of [`solve_quadratic_pair`].
#[derive(Debug, Clone, PartialEq)]
pub struct Solutions {
    /// Isolated real solutions, sorted by x then y.
    pub points: Vec<(f64, f64)>,
    /// True when the resultant vanishes identically (the curves share a
    /// component: infinitely many solutions); `points` then holds only what
    /// the Newton scan found.
    pub degenerate: bool,
}

/// All real solutions of f = g = 0 (degree ≤ 2 each). `scan` is the half
/// width of the square scanned by the Newton cross-check.
pub fn solve_quadratic_pair(f: &Poly2, g: &Poly2, scan: f64) -> Solutions {
    let res = resultant_y(f, g);
    let rs = res.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let degenerate = rs == 0.0;
    let tol = |x: f64, y: f64| {
        let s = 1.0 + x.abs() + y.abs();
        f.eval(x, y).abs() < 1e-8 * s * s && g.eval(x, y).abs() < 1e-8 * s * s
    };
    let mut cand: Vec<(f64, f64)> = Vec::new();
    if !degenerate {
        for x in real_roots(&res) {
            // y from whichever equation has degree ≥ 1 in y at this x.
            let mut ys = Vec::new();
            for e in [f, g] {
                let (a, b, c) = (
                    peval(&e.coeff_y(2), x),
                    peval(&e.coeff_y(1), x),
                    peval(&e.coeff_y(0), x),
                );
                if a.abs() > 1e-12 {
                    let disc = b * b - 4.0 * a * c;
                    let sd = disc.max(0.0).sqrt();
                    ys.push((-b + sd) / (2.0 * a));
                    ys.push((-b - sd) / (2.0 * a));
                } else if b.abs() > 1e-12 {
                    ys.push(-c / b);
                }
            }
            for y in ys {
                if let Some((px, py)) = newton2(f, g, x, y)
                    && tol(px, py)
                {
                    cand.push((px, py));
                }
            }
        }
    }
    let m = 24;
    for i in 0..=m {
        for j in 0..=m {
            let x0 = -scan + 2.0 * scan * i as f64 / m as f64;
            let y0 = -scan + 2.0 * scan * j as f64 / m as f64;
            if let Some((px, py)) = newton2(f, g, x0, y0)
                && tol(px, py)
            {
                cand.push((px, py));
            }
        }
    }
    cand.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut points: Vec<(f64, f64)> = Vec::new();
    for c in cand {
        if !points
            .iter()
            .any(|p| (p.0 - c.0).abs() + (p.1 - c.1).abs() < 1e-6 * (1.0 + c.0.abs() + c.1.abs()))
        {
            points.push(c);
        }
    }
    Solutions { points, degenerate }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circle_and_line_and_two_circles() {
        // x² + y² − 1 = 0 and y − x = 0: (±1/√2, ±1/√2).
        let f = Poly2 {
            monomials: vec![(2, 0, 1.0), (0, 2, 1.0), (0, 0, -1.0)],
        };
        let g = Poly2 {
            monomials: vec![(0, 1, 1.0), (1, 0, -1.0)],
        };
        let s = solve_quadratic_pair(&f, &g, 3.0);
        assert_eq!(s.points.len(), 2);
        let h = 0.5f64.sqrt();
        assert!((s.points[0].0 + h).abs() < 1e-12 && (s.points[1].1 - h).abs() < 1e-12);
        // Ellipse x²/4 + y² = 1 and hyperbola x y = 0.5: x⁴ − 4x² + 1 = 0,
        // four points with x = ±√(2 ± √3).
        let f = Poly2 {
            monomials: vec![(2, 0, 0.25), (0, 2, 1.0), (0, 0, -1.0)],
        };
        let g = Poly2 {
            monomials: vec![(1, 1, 1.0), (0, 0, -0.5)],
        };
        let s = solve_quadratic_pair(&f, &g, 0.5);
        assert_eq!(s.points.len(), 4, "{:?}", s.points);
        let mut xs: Vec<f64> = s.points.iter().map(|p| p.0).collect();
        xs.sort_by(|a, b| a.total_cmp(b));
        let r = (2.0 + 3f64.sqrt()).sqrt();
        assert!((xs[3] - r).abs() < 1e-10 && (xs[0] + r).abs() < 1e-10);
    }

    #[test]
    fn roots_of_quartic() {
        // (x−1)(x−2)(x+3)(x²+1) has real roots −3, 1, 2.
        let p = pmul(
            &pmul(&pmul(&vec![-1.0, 1.0], &vec![-2.0, 1.0]), &vec![3.0, 1.0]),
            &vec![1.0, 0.0, 1.0],
        );
        let r = real_roots(&p);
        assert_eq!(r.len(), 3);
        assert!((r[0] + 3.0).abs() < 1e-12 && (r[2] - 2.0).abs() < 1e-12);
    }

    #[test]
    fn shared_component_is_reported_as_degenerate() {
        // f = (x − y)(x + 1), g = (x − y)(y − 2): common line x = y.
        let f = Poly2 {
            monomials: vec![(2, 0, 1.0), (1, 1, -1.0), (1, 0, 1.0), (0, 1, -1.0)],
        };
        let g = Poly2 {
            monomials: vec![(1, 1, 1.0), (1, 0, -2.0), (0, 2, -1.0), (0, 1, 2.0)],
        };
        assert!(solve_quadratic_pair(&f, &g, 3.0).degenerate);
    }
}
