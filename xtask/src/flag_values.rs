//! The value parsers of the flags: each flag's range is checked once, at parse time, and a
//! value out of it is refused by clap naming the flag (`invalid value '0' for '--stride
//! <STRIDE>': `0` is not a whole number of 1 or more`), exit code 2, before any work or
//! output. Ranges that depend on the data (`--frames` within a sequence) are checked once
//! the data is known, by [`check_frames_within`].

use std::ops::Range;

/// A count of at least 1 (`--stride`, `--keyframe-every`, `--pairs-per-sequence`, ...).
pub fn at_least_one(text: &str) -> Result<usize, String> {
    count_within(text, 1, usize::MAX)
}

/// A count of at least 2 (`--trajectory-frames`: a trajectory of one pose has no ATE).
pub fn at_least_two(text: &str) -> Result<usize, String> {
    count_within(text, 2, usize::MAX)
}

/// A count from 1 to `max` (`--size`).
pub fn one_to(max: usize) -> impl Fn(&str) -> Result<usize, String> + Clone + Send + Sync {
    move |text| count_within(text, 1, max)
}

/// A whole number from `min` to `max`.
fn count_within(text: &str, min: usize, max: usize) -> Result<usize, String> {
    let range = if max == usize::MAX {
        format!("{min} or more")
    } else {
        format!("{min} to {max}")
    };
    text.trim()
        .parse::<usize>()
        .ok()
        .filter(|n| (min..=max).contains(n))
        .ok_or_else(|| format!("`{text}` is not a whole number of {range}"))
}

/// A finite number above 0 (`--extent`).
pub fn positive_f32(text: &str) -> Result<f32, String> {
    let value = positive_f64(text)?;
    // Finite in f64 but beyond f32 (1e39) is not a number the command can use.
    Some(value as f32)
        .filter(|v| v.is_finite())
        .ok_or_else(|| format!("`{text}` is beyond the range of a 32-bit float"))
}

/// A finite number above 0 (`--negatives-per-positive`).
pub fn positive_f64(text: &str) -> Result<f64, String> {
    text.trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite() && *v > 0.0)
        .ok_or_else(|| format!("`{text}` is not a finite number above 0"))
}

/// A number from 0 to 1 (`--score-threshold`: a score is a probability or a similarity).
pub fn unit_interval(text: &str) -> Result<f32, String> {
    text.trim()
        .parse::<f32>()
        .ok()
        .filter(|v| (0.0..=1.0).contains(v))
        .ok_or_else(|| format!("`{text}` is not a number from 0 to 1"))
}

/// A sequence name: one folder of letters, digits, `_` and `-`
/// ([`semgraph::dataset::check_sequence_name`]).
pub fn sequence_name(text: &str) -> Result<String, String> {
    semgraph::dataset::check_sequence_name(text)
        .map(|()| text.to_string())
        .map_err(|e| e.to_string())
}

/// A frame range `A..B` (end exclusive, not empty). Whether the data reaches `B` is checked
/// against the data, by [`check_frames_within`].
pub fn frame_range(text: &str) -> Result<Range<usize>, String> {
    let (a, b) = text
        .split_once("..")
        .ok_or_else(|| format!("`{text}` is not A..B"))?;
    let a: usize = a.trim().parse().map_err(|e| format!("`{a}`: {e}"))?;
    let b: usize = b.trim().parse().map_err(|e| format!("`{b}`: {e}"))?;
    if b <= a {
        return Err(format!("empty range {a}..{b}"));
    }
    Ok(a..b)
}

/// A node count of `reproduce --node-counts`: at least 1, or `none`.
pub fn node_count(text: &str) -> Result<String, String> {
    match text.trim() {
        "none" => Ok("none".into()),
        count => match count.parse::<usize>() {
            Ok(n) if n >= 1 => Ok(n.to_string()),
            _ => Err(format!(
                "`{text}` is not a node count of 1 or more, or `none`"
            )),
        },
    }
}

/// Checks that `--frames` lies within the `available` frames `0..available` of `data`
/// (the data is not clipped to it silently).
///
/// # Errors
/// The range and where the data ends.
pub fn check_frames_within(
    frames: &Option<Range<usize>>,
    available: usize,
    data: &str,
) -> anyhow::Result<()> {
    match frames {
        Some(range) if range.end > available => anyhow::bail!(
            "--frames {}..{}: {data} has frames 0..{available} only",
            range.start,
            range.end
        ),
        _ => Ok(()),
    }
}
