//! The figures of thesis §4.2 (figures 4.1–4.5): derivative estimates of
//! y(t) = sin t + 3 cos(t/10) + t³/100 by backward, forward and central
//! differences, against the true derivatives, with and without coloured
//! noise. Shared by `activeinf finite-differences --out` and the
//! `finite_differences` example.

use activeinf_exact::parse_rational;
use activeinf_sim::finite_difference_study::{derivative_estimates, DerivativeEstimates, DURATION, STUDY_MAX_ORDER};
use activeinf_sim::noise::{ColouredNoise, NoiseError};

use activeinf_plot::{Dash, Figure, LineStyle, Panel, Series, BLACK_RGB, PALETTE};

/// Seed of the coloured noise of figures 4.3–4.5. One seed for all of them,
/// so that the figures differ only in σ and s: the same white noise is
/// filtered with a different kernel or scaled by a different σ.
pub const NOISE_SEED: u64 = 2020;

/// Figures 4.1–4.5 as `(file stem, figure)`, e.g. `("fig4_1_h1e-2_o1", …)`.
pub fn finite_difference_figures() -> Result<Vec<(&'static str, Figure)>, NoiseError> {
    let h = parse_rational("0.01").expect("a decimal");
    figure_specs()
        .into_iter()
        .map(|spec| {
            let noise =
                spec.noise.map(|(sigma, s)| ColouredNoise { sigma: vec![sigma], smoothness: s, seed: NOISE_SEED });
            let study = derivative_estimates(&h, spec.accuracy, DURATION, STUDY_MAX_ORDER, noise.as_ref())?;
            Ok((spec.stem, derivative_figure(&spec.title, &study, spec.scaled)))
        })
        .collect()
}

/// One figure to draw: its file stem, the study behind it and how to scale it.
struct FigureSpec {
    stem: &'static str,
    title: String,
    accuracy: usize,
    noise: Option<(f64, f64)>,
    scaled: bool,
}

fn figure_specs() -> Vec<FigureSpec> {
    let clean = |stem, title: &str, accuracy| FigureSpec {
        stem,
        title: title.to_string(),
        accuracy,
        noise: None,
        scaled: false,
    };
    let noisy = |stem, label: &str, sigma: f64, s: f64, scaled| FigureSpec {
        stem,
        title: format!(
            "Figure {label}: coloured noise σ = {sigma:e}, s = {s} s (seed {NOISE_SEED}), h = 0.01 s, o = 1{}",
            if scaled { ", zoomed to the truth" } else { "" }
        ),
        accuracy: 1,
        noise: Some((sigma, s)),
        scaled,
    };
    vec![
        clean(
            "fig4_1_h1e-2_o1",
            "Figure 4.1: derivatives of y(t) = sin t + 3 cos(t/10) + t³/100, h = 0.01 s, O(h) (o = 1)",
            1,
        ),
        clean(
            "fig4_2_h1e-2_o2",
            "Figure 4.2: derivatives of y(t) = sin t + 3 cos(t/10) + t³/100, h = 0.01 s, O(h²) (o = 2)",
            2,
        ),
        noisy("fig4_3a_sigma1e-3_s0.5_full", "4.3a", 1e-3, 0.5, false),
        noisy("fig4_3b_sigma1e-3_s0.5_scaled", "4.3b", 1e-3, 0.5, true),
        noisy("fig4_4a_sigma1e-3_s0.3", "4.4a", 1e-3, 0.3, false),
        noisy("fig4_4b_sigma1e-3_s0.1", "4.4b", 1e-3, 0.1, false),
        noisy("fig4_5a_sigma2e-3_s0.5", "4.5a", 2e-3, 0.5, false),
        noisy("fig4_5b_sigma5e-3_s0.5", "4.5b", 5e-3, 0.5, false),
    ]
}

/// `y⁽ᵈ⁾` with superscript digits.
fn derivative_name(d: usize) -> String {
    const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let digits: String = d.to_string().chars().map(|c| DIGITS[c.to_digit(10).unwrap_or(0) as usize]).collect();
    format!("y⁽{digits}⁾(t)")
}

/// True derivatives solid black; backward dashed, forward dotted, central
/// dash-dotted, as in the thesis, and each in its own colour.
fn styles() -> [(String, LineStyle); 4] {
    [
        // Wider, and drawn first, so that it shows around estimates on top of it.
        ("true derivative".to_string(), LineStyle { width: 3, ..LineStyle::solid(BLACK_RGB) }),
        ("backward".to_string(), LineStyle::dashed(PALETTE[0], Dash::Dashed)),
        ("forward".to_string(), LineStyle::dashed(PALETTE[1], Dash::Dotted)),
        ("central".to_string(), LineStyle::dashed(PALETTE[2], Dash::DashDot)),
    ]
}

fn derivative_figure(title: &str, study: &DerivativeEstimates, scaled: bool) -> Figure {
    let [truth_style, rest @ ..] = styles();
    let panels = (0..study.truth.len())
        .map(|d| {
            let mut series = vec![Series::from_samples(
                truth_style.0.clone(),
                truth_style.1,
                &study.times,
                study.truth[d].iter().map(|&v| Some(v)),
            )];
            for (column, (label, style)) in study.estimates.iter().zip(&rest) {
                series.push(Series::from_samples(
                    label.clone(),
                    *style,
                    &study.times,
                    column.orders[d].iter().copied(),
                ));
            }
            let mut panel = Panel::lines(derivative_name(d), series).x_label("t [s]");
            if scaled {
                // The true derivative's range with half its span again on
                // either side: the noisy estimates are clipped.
                let (lo, hi) = study.truth[d]
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| (lo.min(v), hi.max(v)));
                let pad = (0.5 * (hi - lo)).max(1e-3 * hi.abs().max(lo.abs())).max(1e-12);
                panel = panel.y_range(lo - pad, hi + pad);
            }
            panel
        })
        .collect();
    Figure::new(title, 2, panels).with_legend(styles().to_vec())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn superscript_names() {
        assert_eq!(derivative_name(0), "y⁽⁰⁾(t)");
        assert_eq!(derivative_name(6), "y⁽⁶⁾(t)");
    }

    #[test]
    fn the_eight_figures_of_section_4_2() {
        let figures = finite_difference_figures().unwrap();
        assert_eq!(figures.len(), 8);
        assert_eq!(figures[0].0, "fig4_1_h1e-2_o1");
        assert!(figures[0].1.to_svg().unwrap().contains("<svg"));
    }
}
