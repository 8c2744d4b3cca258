//! Measurements of a tilled bed, from particle positions alone (SI units):
//! surface height profiles, ditch width, disturbed width and tracer displacements.

use serde::Serialize;

/// A particle as the measurements see it: centre [m] and radius [m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grain {
    /// Centre (x along travel, y across, z up).
    pub x: [f64; 3],
    /// Radius.
    pub r: f64,
}

/// A surface height profile across the bin at one cross-section.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Profile {
    /// Cross-section position along the travel direction [m].
    pub x_m: f64,
    /// Bin centres across the bin [m].
    pub y_m: Vec<f64>,
    /// Surface height per bin [m]: the highest particle top in the slab (floor height if empty).
    pub z_m: Vec<f64>,
}

/// Surface profile at `x`: the top z + r of particles whose centre lies within
/// `half_slab` of the cross-section, binned across [y_min, y_max] in `bins` bins.
pub fn surface_profile(
    grains: &[Grain],
    x: f64,
    half_slab: f64,
    y_range: (f64, f64),
    bins: usize,
    floor_z: f64,
) -> Profile {
    let dy = (y_range.1 - y_range.0) / bins as f64;
    let mut z = vec![floor_z; bins];
    for g in grains.iter().filter(|g| (g.x[0] - x).abs() <= half_slab) {
        // A sphere covers the bins its horizontal extent overlaps.
        let lo = (((g.x[1] - g.r - y_range.0) / dy).floor().max(0.0)) as usize;
        let hi = (((g.x[1] + g.r - y_range.0) / dy).floor().max(0.0) as usize).min(bins - 1);
        for (b, zb) in z.iter_mut().enumerate().take(hi + 1).skip(lo) {
            let yc = y_range.0 + (b as f64 + 0.5) * dy;
            let h2 = g.r * g.r - (yc - g.x[1]).powi(2);
            let top = g.x[2] + if h2 > 0.0 { h2.sqrt() } else { 0.0 };
            *zb = zb.max(top);
        }
    }
    let y_m = (0..bins)
        .map(|b| y_range.0 + (b as f64 + 0.5) * dy)
        .collect();
    Profile {
        x_m: x,
        y_m,
        z_m: z,
    }
}

/// Mean height [m] of the bed surface z_s(x, y) = max over spheres above (x, y) of
/// z + √(r² − d²) (d the horizontal distance to the centre; the floor `floor_z`
/// where no sphere lies above), sampled on a square grid of spacing `h` over
/// `x_range` × `y_range`: the volume under the surface per unit area. Each sphere
/// raises the grid points under its footprint (O(N (r/h)²)).
pub fn mean_surface_height(
    grains: &[Grain],
    x_range: (f64, f64),
    y_range: (f64, f64),
    h: f64,
    floor_z: f64,
) -> f64 {
    let nx = (((x_range.1 - x_range.0) / h).floor() as usize).max(1);
    let ny = (((y_range.1 - y_range.0) / h).floor() as usize).max(1);
    let mut z = vec![floor_z; nx * ny];
    let index = |v: f64, lo: f64, n: usize| (((v - lo) / h - 0.5).max(0.0) as usize).min(n - 1);
    for g in grains {
        let (i0, i1) = (
            index(g.x[0] - g.r, x_range.0, nx),
            index(g.x[0] + g.r, x_range.0, nx),
        );
        let (j0, j1) = (
            index(g.x[1] - g.r, y_range.0, ny),
            index(g.x[1] + g.r, y_range.0, ny),
        );
        for i in i0..=(i1 + 1).min(nx - 1) {
            let x = x_range.0 + (i as f64 + 0.5) * h;
            for j in j0..=(j1 + 1).min(ny - 1) {
                let y = y_range.0 + (j as f64 + 0.5) * h;
                let h2 = g.r * g.r - (x - g.x[0]).powi(2) - (y - g.x[1]).powi(2);
                if h2 > 0.0 {
                    let zz = &mut z[i * ny + j];
                    *zz = zz.max(g.x[2] + h2.sqrt());
                }
            }
        }
    }
    z.iter().sum::<f64>() / z.len() as f64
}

/// Width [m] of the ditch at a profile: the contiguous run of bins around the tool
/// line `y_tool` whose surface lies more than `threshold` below the undisturbed
/// surface `z0`. Zero when the bin at the tool line is not below the threshold.
pub fn ditch_width(p: &Profile, z0: f64, threshold: f64, y_tool: f64) -> f64 {
    let below = |b: usize| p.z_m[b] < z0 - threshold;
    let Some(c) = (0..p.y_m.len()).min_by(|&a, &b| {
        (p.y_m[a] - y_tool)
            .abs()
            .total_cmp(&(p.y_m[b] - y_tool).abs())
    }) else {
        return 0.0;
    };
    if !below(c) {
        return 0.0;
    }
    let (mut lo, mut hi) = (c, c);
    while lo > 0 && below(lo - 1) {
        lo -= 1;
    }
    while hi + 1 < p.y_m.len() && below(hi + 1) {
        hi += 1;
    }
    let dy = if p.y_m.len() > 1 {
        p.y_m[1] - p.y_m[0]
    } else {
        0.0
    };
    (hi - lo + 1) as f64 * dy
}

/// Width [m] across which particles moved more than `threshold` [m] (soil throw /
/// disturbed width): the y-extent of the displaced particles.
pub fn disturbed_width(before: &[Grain], after: &[Grain], threshold: f64) -> f64 {
    let ys: Vec<f64> = before
        .iter()
        .zip(after)
        .filter(|(a, b)| {
            ((0..3).map(|k| (b.x[k] - a.x[k]).powi(2)).sum::<f64>()).sqrt() > threshold
        })
        .map(|(a, _)| a.x[1])
        .collect();
    if ys.is_empty() {
        return 0.0;
    }
    ys.iter().cloned().fold(f64::MIN, f64::max) - ys.iter().cloned().fold(f64::MAX, f64::min)
}

/// Mean displacement [m] (x, y, z) of the particles initially inside a box.
pub fn region_displacement(
    before: &[Grain],
    after: &[Grain],
    lo: [f64; 3],
    hi: [f64; 3],
) -> Option<[f64; 3]> {
    let inside: Vec<usize> = (0..before.len())
        .filter(|&i| (0..3).all(|k| before[i].x[k] >= lo[k] && before[i].x[k] <= hi[k]))
        .collect();
    if inside.is_empty() {
        return None;
    }
    let n = inside.len() as f64;
    let mut d = [0.0; 3];
    for &i in &inside {
        for (k, dk) in d.iter_mut().enumerate() {
            *dk += (after[i].x[k] - before[i].x[k]) / n;
        }
    }
    Some(d)
}

/// Mean and sample standard deviation.
pub fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let sd = if v.len() > 1 {
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    } else {
        0.0
    };
    (m, sd)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_surface_height_of_a_square_layer_of_spheres() {
        // Spheres of radius r on a square lattice of spacing 2r, centres at z = r: the
        // surface is z = r + √(r² − d²) inside each footprint circle, r outside it.
        // Its mean over a cell (2r)² is r + (2/3)πr³/(4r²) = r (1 + π/6).
        let r = 0.005;
        let grains: Vec<Grain> = (0..20)
            .flat_map(|i| {
                (0..20).map(move |j| Grain {
                    x: [(2 * i + 1) as f64 * r, (2 * j + 1) as f64 * r, r],
                    r,
                })
            })
            .collect();
        let m = mean_surface_height(&grains, (0.0, 40.0 * r), (0.0, 40.0 * r), r / 20.0, r);
        let exact = r * (1.0 + std::f64::consts::PI / 6.0);
        assert!((m - exact).abs() < 2e-3 * exact, "{m} vs {exact}");
    }

    /// A synthetic bed: a layer of spheres on a square grid with top at 0.1 m, with a
    /// trench of known width cut out around y = 0.
    fn bed(trench: f64) -> Vec<Grain> {
        let r = 0.0025;
        let mut g = Vec::new();
        for ix in 0..40 {
            for iy in -60..=60 {
                let y = iy as f64 * 2.0 * r;
                if y.abs() < 0.5 * trench {
                    continue;
                }
                g.push(Grain {
                    x: [ix as f64 * 2.0 * r, y, 0.1 - r],
                    r,
                });
            }
        }
        g
    }

    #[test]
    fn trench_width_is_recovered_to_a_particle_diameter() {
        for trench in [0.0, 0.05, 0.1, 0.17] {
            let p = surface_profile(&bed(trench), 0.05, 0.005, (-0.15, 0.15), 300, 0.0);
            let w = ditch_width(&p, 0.1, 0.01, 0.0);
            // m spheres removed (centres |y| < trench/2 on a 5 mm grid) leave a gap of
            // m·5 mm between the edges of the innermost remaining spheres.
            let removed = (-60..=60)
                .filter(|&i| (i as f64 * 0.005).abs() < 0.5 * trench)
                .count() as f64;
            let expected = removed * 0.005;
            assert!(
                (w - expected).abs() <= 0.0011,
                "trench {trench}: {w} vs {expected}"
            );
        }
    }

    #[test]
    fn undisturbed_bed_has_zero_ditch_and_disturbed_width() {
        let g = bed(0.0);
        let p = surface_profile(&g, 0.1, 0.005, (-0.15, 0.15), 120, 0.0);
        assert_eq!(ditch_width(&p, 0.1, 0.005, 0.0), 0.0);
        assert_eq!(disturbed_width(&g, &g, 1e-3), 0.0);
    }

    #[test]
    fn region_displacement_is_the_mean_shift() {
        let g = bed(0.0);
        let moved: Vec<Grain> = g
            .iter()
            .map(|p| Grain {
                x: [p.x[0] + 0.01, p.x[1] - 0.002, p.x[2] + 0.003],
                r: p.r,
            })
            .collect();
        let d = region_displacement(&g, &moved, [0.0, -0.02, 0.0], [0.05, 0.02, 0.2]).unwrap();
        assert!(
            (d[0] - 0.01).abs() < 1e-15
                && (d[1] + 0.002).abs() < 1e-15
                && (d[2] - 0.003).abs() < 1e-15
        );
        assert_eq!(disturbed_width(&g, &moved, 1e-3), 0.6);
    }
}
