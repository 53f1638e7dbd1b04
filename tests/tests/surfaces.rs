//! Surface rules (Section 3, with NOTES.md item 4): b² rules, total-degree reproduction, product
//! and radial weights, tensor products, exact fractions.

use proptest::prelude::*;
use wlsub_core::surface::surface_rules;
use wlsub_core::{Combine, SchemeParams, SurfaceFit, SurfaceParams, Weight, WindowKind};

proptest! {
    #![proptest_config(ProptestConfig { cases: 60, .. ProptestConfig::default() })]

    #[test]
    fn surface_rules_reproduce_total_degree_polynomials(
        kind in 0usize..4, even in any::<bool>(), nu in 1usize..3, arity in 2usize..4,
        degree in 0usize..3, radial in any::<bool>(), tensor in any::<bool>()) {
        let weight = [Weight::Uniform, Weight::Inverse { power: 1.0 },
                      Weight::Gaussian { sigma: 1.5 }, Weight::Cosine][kind].clone();
        let window = if even { WindowKind::Even } else { WindowKind::Odd };
        let len = if even { 2 * nu } else { 2 * nu + 1 };
        let degree = degree.min(len - 1);
        let params = SurfaceParams {
            curve: SchemeParams::default().with_weight(weight).with_window(window).with_nu(nu)
                .with_arity(arity).with_degree(degree),
            fit: if tensor { SurfaceFit::Tensor } else { SurfaceFit::Total },
            // Radial weights are for total-degree fits only (tensor + radial is refused).
            combine: if radial && !tensor { Combine::Radial } else { Combine::Product },
        };
        let rules = surface_rules(&params, 4).expect("rules");
        prop_assert_eq!(rules.rules.len(), arity * arity);
        let m = rules.nodes.len();
        for rule in &rules.rules {
            let [x, y] = rule.offset;
            for a in 0..=degree {
                for c in 0..=(degree - a) {
                    let mut value = 0.0;
                    for (i, &l) in rules.nodes.iter().enumerate() {
                        for (j, &d) in rules.nodes.iter().enumerate() {
                            value += rule.weights[i * m + j]
                                * (l as f64).powi(a as i32) * (d as f64).powi(c as i32);
                        }
                    }
                    let expect = x.powi(a as i32) * y.powi(c as i32);
                    prop_assert!((value - expect).abs() < 1e-9, "x^{} y^{}: {} vs {}", a, c, value, expect);
                }
            }
        }
    }
}

#[test]
fn sixteen_point_scheme_is_a_four_by_four_window() {
    // Figures 5-6: the "16-point" surface scheme is the even window with ν = 2.
    let params = SurfaceParams {
        curve: SchemeParams::default()
            .with_window(WindowKind::Even)
            .with_nu(2),
        ..SurfaceParams::default()
    };
    let rules = surface_rules(&params, 0).expect("rules");
    assert_eq!(rules.nodes, vec![-1, 0, 1, 2]);
    assert!(rules.rules.iter().all(|r| r.weights.len() == 16));
    // Uniform weights, total degree 1 on a symmetric 4×4 window: the LS plane,
    // weight 1/16 + (x-1/2)(λ-1/2)/20 + (y-1/2)(δ-1/2)/20.
    let r = &rules.rules[0];
    let [x, y] = r.offset;
    for (i, l) in [-1.0, 0.0, 1.0, 2.0].iter().enumerate() {
        for (j, d) in [-1.0, 0.0, 1.0, 2.0].iter().enumerate() {
            let expect = 1.0 / 16.0 + (x - 0.5) * (l - 0.5) / 20.0 + (y - 0.5) * (d - 0.5) / 20.0;
            assert!((r.weights[i * 4 + j] - expect).abs() < 1e-15);
        }
    }
    assert!(r.exact.is_some());
}

#[test]
fn inverse_product_weights_interpolate_where_the_point_is_a_node() {
    // Ternary odd window: (x, y) = (0, 0) is a node with a doubly infinite weight.
    let params = SurfaceParams {
        curve: SchemeParams::default()
            .with_arity(3)
            .with_weight(Weight::Inverse { power: 1.0 }),
        ..SurfaceParams::default()
    };
    let rules = surface_rules(&params, 0).expect("rules");
    let centre = &rules.rules[4];
    assert_eq!(centre.offset, [0.0, 0.0]);
    for (k, w) in centre.weights.iter().enumerate() {
        assert!(
            (w - if k == 4 { 1.0 } else { 0.0 }).abs() < 1e-12,
            "{k}: {w}"
        );
    }
    for r in &rules.rules {
        assert!(r.weights.iter().all(|w| w.is_finite()));
        assert!((r.weights.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }
}
