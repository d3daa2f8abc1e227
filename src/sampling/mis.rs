//! Multiple importance sampling weights (Veach 1997 §9.2), written as ratios so that huge or
//! delta (infinite) densities give finite weights instead of ∞/∞ = NaN.

/// Weight for a sample from strategy f (nf samples, density f_pdf) against strategy g.
/// Zero when f could not have produced it; 1 when f is a delta and g is not.
#[inline]
fn ratio_weight(nf: u32, f_pdf: f32, ng: u32, g_pdf: f32, power: bool) -> f32 {
    debug_assert!(
        f_pdf >= 0.0 && g_pdf >= 0.0,
        "MIS pdfs must be ≥ 0 (got {f_pdf}, {g_pdf})"
    );
    // NaN fails every comparison below; reject it here so release builds return 0.
    if f_pdf.is_nan() || g_pdf.is_nan() {
        return 0.0;
    }
    let f = nf as f32 * f_pdf;
    let g = ng as f32 * g_pdf;
    if f <= 0.0 {
        return 0.0;
    }
    if f.is_infinite() {
        // Two deltas that can both produce the sample: split evenly so weights still sum to 1.
        return if g.is_infinite() { 0.5 } else { 1.0 };
    }
    // f finite and > 0: g/f may overflow to ∞ (weight → 0) but never turns NaN.
    let r = g / f;
    let r = if power { r * r } else { r };
    1.0 / (1.0 + r)
}

/// Balance heuristic nf·f / (nf·f + ng·g).
#[inline]
pub fn balance_heuristic(nf: u32, f_pdf: f32, ng: u32, g_pdf: f32) -> f32 {
    ratio_weight(nf, f_pdf, ng, g_pdf, false)
}

/// Power heuristic (β = 2) (nf·f)² / ((nf·f)² + (ng·g)²), computed as 1/(1 + (ng·g / nf·f)²) so
/// the squares cannot overflow f32 for pdfs above ~1.8e19.
#[inline]
pub fn power_heuristic(nf: u32, f_pdf: f32, ng: u32, g_pdf: f32) -> f32 {
    ratio_weight(nf, f_pdf, ng, g_pdf, true)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_match_the_textbook_formula_where_it_is_finite() {
        for &(f, g) in &[(1.0f32, 1.0f32), (2.0, 0.5), (0.1, 3.0), (7.0, 0.0)] {
            let p = power_heuristic(1, f, 1, g);
            let b = balance_heuristic(1, f, 1, g);
            assert!((p - f * f / (f * f + g * g)).abs() < 1e-6);
            assert!((b - f / (f + g)).abs() < 1e-6);
        }
        assert!((power_heuristic(2, 1.0, 1, 1.0) - 0.8).abs() < 1e-6);
        assert!((balance_heuristic(1, 1.0, 3, 1.0) - 0.25).abs() < 1e-6);
    }

    #[test]
    fn huge_pdfs_give_finite_weights_that_sum_to_one() {
        for &(f, g) in &[
            (1e30f32, 1e30f32),
            (1e30, 1.0),
            (1.0, 1e30),
            (3e38, 2e38),
            (1e-30, 1e30),
        ] {
            let (a, b) = (power_heuristic(1, f, 1, g), power_heuristic(1, g, 1, f));
            assert!(a.is_finite() && b.is_finite(), "{f} {g}: {a} {b}");
            assert!((a + b - 1.0).abs() < 1e-6, "{f} {g}: {a} + {b}");
            let (a, b) = (balance_heuristic(1, f, 1, g), balance_heuristic(1, g, 1, f));
            assert!((a + b - 1.0).abs() < 1e-6, "{f} {g}: {a} + {b}");
        }
        assert!((power_heuristic(1, 1e30, 1, 1e30) - 0.5).abs() < 1e-6);
        // The naive formula overflows here: (1e30)² = ∞ in f32, and ∞/∞ = NaN.
        assert!((1e30f32 * 1e30 / (1e30 * 1e30 + 1e30 * 1e30)).is_nan());
    }

    #[test]
    fn delta_and_zero_pdfs() {
        let inf = f32::INFINITY;
        assert_eq!(power_heuristic(1, inf, 1, 5.0), 1.0);
        assert_eq!(power_heuristic(1, 5.0, 1, inf), 0.0);
        assert_eq!(power_heuristic(1, inf, 1, inf), 0.5);
        assert_eq!(power_heuristic(1, 0.0, 1, 0.0), 0.0);
        assert_eq!(balance_heuristic(1, 0.0, 1, 2.0), 0.0);
        assert_eq!(balance_heuristic(0, 1.0, 1, 2.0), 0.0);
        assert_eq!(power_heuristic(1, 2.0, 0, 2.0), 1.0);
    }
}
