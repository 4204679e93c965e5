//! Colours: the qualitative palette of computational paths (drawings of information graphs), the
//! colour-blind-safe palette of the charts, and hues generated beyond them.

/// Twelve qualitative colours, strong enough for thin lines on white and mutually distinct (hues spread
/// round the wheel, alternating dark and light; no grey, which marks exchanges on no path).
const BASE: [&str; 12] = [
    "#1f77b4", // blue
    "#d62728", // red
    "#2ca02c", // green
    "#ff7f0e", // orange
    "#9467bd", // purple
    "#17becf", // cyan
    "#8c564b", // brown
    "#e377c2", // pink
    "#bcbd22", // olive
    "#1a1a80", // navy
    "#e6a800", // amber
    "#00876c", // teal
];

/// `n` colours for `n` computational paths, as `#rrggbb` strings: a qualitative palette.
///
/// The first twelve are a fixed hand-picked palette. Each further colour is chosen from a fixed set of
/// candidates (48 hues at four saturation/lightness levels, none too light to see on white) as the one
/// farthest, in CIELAB colour difference, from every colour chosen before it and from the greys used for
/// exchanges on no path; so hues are cycled with varied lightness, and every new colour is as distinct
/// as the candidates allow. After all 171 candidates are used (beyond 183 paths) the
/// sequence repeats.
/// Deterministic: `path_colors(n)` is a prefix of `path_colors(n + 1)`.
///
/// Complexity: O(n · C) with C = 171 candidates.
///
/// ```
/// let c = dyndiag_draw::path_colors(20);
/// assert_eq!(c.len(), 20);
/// assert!(c.iter().all(|s| s.len() == 7 && s.starts_with('#')));
/// assert_eq!(c[..5], dyndiag_draw::path_colors(5)[..]);
/// ```
pub fn path_colors(n: usize) -> Vec<String> {
    let mut out: Vec<String> = BASE.iter().take(n).map(|c| (*c).to_string()).collect();
    if n <= BASE.len() {
        return out;
    }
    let candidates: Vec<((u8, u8, u8), [f64; 3])> = candidates();
    let mut used = vec![false; candidates.len()];
    // Distance of every candidate to the nearest colour taken so far (and to the greys).
    let mut nearest = vec![f64::INFINITY; candidates.len()];
    let taken = BASE
        .iter()
        .map(|c| parse_hex(c))
        .chain(AVOID.iter().map(|c| parse_hex(c)));
    for rgb in taken {
        let lab = lab(rgb);
        for (d, (_, c)) in nearest.iter_mut().zip(&candidates) {
            *d = d.min(delta_e(&lab, c));
        }
    }
    let mut sequence: Vec<String> = Vec::new();
    while out.len() < n {
        if sequence.len() == candidates.len() {
            let i = (out.len() - BASE.len()) % sequence.len();
            out.push(sequence[i].clone());
            continue;
        }
        let (best, _) = nearest.iter().enumerate().filter(|&(i, _)| !used[i]).fold(
            (usize::MAX, f64::NEG_INFINITY),
            |acc, (i, &d)| {
                if d > acc.1 { (i, d) } else { acc }
            },
        );
        used[best] = true;
        let (rgb, lab) = candidates[best];
        for (d, (_, c)) in nearest.iter_mut().zip(&candidates) {
            *d = d.min(delta_e(&lab, c));
        }
        let hex = hex(rgb);
        sequence.push(hex.clone());
        out.push(hex);
    }
    out
}

/// The colour of path `i` (0-based), as in [`path_colors`]. O(i · C) (the sequence is greedy).
pub fn path_color(i: usize) -> String {
    path_colors(i + 1).pop().expect("one colour")
}

/// Greys of the drawing (exchange on no path, ribbon) and white, kept away from path colours.
const AVOID: [&str; 3] = ["#9a9a9a", "#e2e2e2", "#ffffff"];

fn candidates() -> Vec<((u8, u8, u8), [f64; 3])> {
    let levels = [(0.85, 0.30), (0.70, 0.42), (0.90, 0.52), (0.55, 0.36)];
    let mut out = Vec::new();
    for &(s, l) in &levels {
        for k in 0..48 {
            let rgb = hsl_to_rgb(k as f64 * 7.5, s, l);
            let lab = lab(rgb);
            // keep colours dark enough to show as thin lines on white
            if lab[0] <= 72.0 {
                out.push((rgb, lab));
            }
        }
    }
    out
}

fn parse_hex(s: &str) -> (u8, u8, u8) {
    let v = u32::from_str_radix(&s[1..], 16).unwrap_or(0);
    ((v >> 16) as u8, (v >> 8) as u8, v as u8)
}

/// sRGB (D65) to CIELAB.
fn lab((r, g, b): (u8, u8, u8)) -> [f64; 3] {
    let lin = |c: u8| {
        let c = f64::from(c) / 255.0;
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    };
    let (r, g, b) = (lin(r), lin(g), lin(b));
    let x = (0.4124 * r + 0.3576 * g + 0.1805 * b) / 0.95047;
    let y = 0.2126 * r + 0.7152 * g + 0.0722 * b;
    let z = (0.0193 * r + 0.1192 * g + 0.9505 * b) / 1.08883;
    let f = |t: f64| {
        if t > 0.008856 {
            t.cbrt()
        } else {
            7.787 * t + 16.0 / 116.0
        }
    };
    let (fx, fy, fz) = (f(x), f(y), f(z));
    [116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)]
}

/// CIE76 colour difference.
fn delta_e(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// HSL (hue in degrees, saturation and lightness in 0..=1) to 8-bit RGB.
///
/// ```
/// assert_eq!(dyndiag_draw::palette::hsl_to_rgb(240.0, 1.0, 0.5), (0, 0, 255));
/// ```
pub fn hsl_to_rgb(h: f64, s: f64, l: f64) -> (u8, u8, u8) {
    let c = (1.0 - (2.0 * l - 1.0).abs()) * s;
    let hp = h / 60.0;
    let x = c * (1.0 - (hp.rem_euclid(2.0) - 1.0).abs());
    let (r, g, b) = match hp as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = l - c / 2.0;
    let to = |v: f64| ((v + m) * 255.0).round().clamp(0.0, 255.0) as u8;
    (to(r), to(g), to(b))
}

/// An 8-bit RGB colour as `#rrggbb`.
pub fn hex((r, g, b): (u8, u8, u8)) -> String {
    format!("#{r:02x}{g:02x}{b:02x}")
}

/// Seven colour-blind-safe colours for the lines of charts (the Okabe–Ito palette with indigo for
/// its yellow and black): blue, bluish green, vermillion, reddish purple, orange, sky blue, indigo.
pub const CATEGORICAL: [&str; 7] = [
    "#0072b2", // blue
    "#009e73", // bluish green
    "#d55e00", // vermillion
    "#cc79a7", // reddish purple
    "#e69f00", // orange
    "#56b4e9", // sky blue
    "#332288", // indigo
];

/// The `i`-th colour of a chart's lines: [`CATEGORICAL`], then [`generated_colour`] from 0 on.
///
/// ```
/// use dyndiag_draw::palette::{CATEGORICAL, categorical, generated_colour};
/// assert_eq!(categorical(2), CATEGORICAL[2]);
/// assert_eq!(categorical(9), generated_colour(2));
/// ```
pub fn categorical(i: usize) -> String {
    CATEGORICAL
        .get(i)
        .map_or_else(|| generated_colour(i - CATEGORICAL.len()), |c| (*c).to_string())
}

/// A colour beyond the palettes: the `k`-th of hues spaced by the golden angle, dark enough for
/// white paper (lightness alternating between two levels).
pub fn generated_colour(k: usize) -> String {
    let hue = (k as f64 * 137.507_764 + 20.0) % 360.0;
    hex(hsl_to_rgb(
        hue,
        0.70,
        if k.is_multiple_of(2) { 0.38 } else { 0.50 },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distinct_for_many_paths() {
        let c = path_colors(BASE.len() + candidates().len());
        let mut sorted = c.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), c.len());
    }

    #[test]
    fn repeats_after_the_candidates() {
        assert_eq!(candidates().len(), 171, "the documentation gives this number");
        let k = BASE.len() + candidates().len();
        let c = path_colors(k + 3);
        assert_eq!(c[k..], c[BASE.len()..BASE.len() + 3]);
    }

    #[test]
    fn far_from_each_other() {
        // the greedy choice keeps the first 30 colours well apart
        let c: Vec<[f64; 3]> = path_colors(30).iter().map(|s| lab(parse_hex(s))).collect();
        for i in 0..c.len() {
            for j in 0..i {
                assert!(delta_e(&c[i], &c[j]) > 12.0, "{i} {j}");
            }
        }
    }

    #[test]
    fn primaries() {
        assert_eq!(hsl_to_rgb(0.0, 1.0, 0.5), (255, 0, 0));
        assert_eq!(hsl_to_rgb(120.0, 1.0, 0.5), (0, 255, 0));
        assert_eq!(hsl_to_rgb(240.0, 1.0, 0.5), (0, 0, 255));
    }

    #[test]
    fn generated_colours_are_distinct() {
        let c: Vec<String> = (0..40).map(generated_colour).collect();
        let mut sorted = c.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), c.len());
        // the first ones, as the charts have always drawn them
        assert_eq!(generated_colour(0), "#a54a1d");
    }
}
