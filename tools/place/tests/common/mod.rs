//! Shared by the zone tests: the gap rule checked by brute force.

use ldpm_formats::particles::Particles;

/// Every particle against every node (surface nodes with the fictitious radius of their
/// local d0, 1.1 d_min / 2): the clear gap at least `gap_factor` × the sum of the radii.
pub fn assert_gap_rule_by_brute_force(p: &Particles) {
    let z = p.zoning.as_ref().expect("a zoned set");
    let ns = p.surface_count();
    let r_of = |i: usize| {
        if i < ns {
            0.5 * 1.1 * z.d_min(p.positions[i])
        } else {
            0.5 * p.diameters[i]
        }
    };
    for i in ns..p.len() {
        for j in 0..i {
            let (a, b) = (p.positions[i], p.positions[j]);
            let dist =
                ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
            let (ri, rj) = (r_of(i), r_of(j));
            assert!(
                dist - ri - rj >= p.gap_factor * (ri + rj) * (1.0 - 1e-9),
                "nodes {j} and {i}: clear gap {} below {} × ({ri} + {rj})",
                dist - ri - rj,
                p.gap_factor
            );
        }
    }
}
