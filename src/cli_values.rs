//! Parsers of the CLI's values: each refuses what it cannot use with its own message (clap
//! names the flag), so no number reaches the solvers unchecked.

/// The most collocation segments a phase may start with (the refinement's own cap).
pub const MAX_GRID: usize = biped_model::refinement::MAX_SEGMENTS;

/// A finite number (`inf`, `NaN` and overflowing literals such as `1e309` are refused).
pub fn finite(s: &str) -> Result<f64, String> {
    let x: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number"))?;
    if x.is_finite() {
        Ok(x)
    } else {
        Err(format!("must be a finite number, got `{s}`"))
    }
}

fn count(s: &str, lo: usize, hi: usize, what: &str) -> Result<usize, String> {
    let t = s.trim();
    let n: i128 = t
        .parse()
        .map_err(|_| format!("`{s}` is not a whole number"))?;
    if n < lo as i128 || n > hi as i128 {
        return Err(format!("{what} must lie in {lo}..={hi}, got {n}"));
    }
    Ok(n as usize)
}

/// Segments of one phase's starting grid.
pub fn segments(s: &str) -> Result<usize, String> {
    count(s, 1, MAX_GRID, "a phase's segment count")
}

/// Rounds of mesh refinement.
pub fn refinements(s: &str) -> Result<usize, String> {
    count(s, 0, 10, "the number of refinement rounds")
}

/// Iteration limit of one solve.
pub fn iterations(s: &str) -> Result<usize, String> {
    count(s, 1, 1_000_000, "the iteration limit")
}

/// Detail of the solver log.
pub fn print_level(s: &str) -> Result<u8, String> {
    count(s, 0, 5, "the print level").map(|n| n as u8)
}

/// Grid points per side of a feedback table.
pub fn grid_points(s: &str) -> Result<usize, String> {
    count(s, 1, 50, "points per side")
}

/// Steps of a simulation.
pub fn steps(s: &str) -> Result<usize, String> {
    count(s, 0, 10_000, "the number of steps")
}

/// A number in [0, 1].
pub fn unit_interval(s: &str) -> Result<f64, String> {
    let x = finite(s)?;
    if (0.0..=1.0).contains(&x) {
        Ok(x)
    } else {
        Err(format!("must lie in [0, 1], got {x}"))
    }
}

/// A positive finite number.
pub fn positive(s: &str) -> Result<f64, String> {
    let x = finite(s)?;
    if x > 0.0 {
        Ok(x)
    } else {
        Err(format!("must be positive, got {x}"))
    }
}

/// I/N with 0 ≤ I < N (a shard of N).
pub fn shard(s: &str) -> Result<[usize; 2], String> {
    let (i, n) = s
        .split_once('/')
        .ok_or_else(|| format!("`{s}` is not I/N (for example 0/4)"))?;
    let n = count(n, 1, 1_000_000, "the number of shards N")?;
    let i = count(i, 0, n - 1, "the shard index I (0 ≤ I < N)")?;
    Ok([i, n])
}

/// INDEX=VALUE.
pub fn index_value(s: &str) -> Result<(usize, f64), String> {
    let (k, v) = s
        .split_once('=')
        .ok_or_else(|| format!("`{s}` is not INDEX=VALUE (for example 3=0.05)"))?;
    Ok((count(k, 0, 1_000, "the coordinate index")?, finite(v)?))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn finite_accepts_exactly_the_finite_floats(x in any::<f64>()) {
            let s = format!("{x:?}");
            match finite(&s) {
                Ok(y) => { prop_assert!(x.is_finite()); prop_assert_eq!(y, x); }
                Err(m) => { prop_assert!(!x.is_finite()); prop_assert!(m.contains("finite")); }
            }
        }

        #[test]
        fn finite_never_panics(s in ".{0,40}") {
            let _ = finite(&s);
        }

        #[test]
        fn counts_in_range_and_nothing_else(n in any::<i64>(), s in ".{0,20}") {
            let r = segments(&n.to_string());
            prop_assert_eq!(r.is_ok(), (1..=MAX_GRID as i64).contains(&n));
            if let Ok(k) = r { prop_assert_eq!(k as i64, n); }
            let _ = (segments(&s), refinements(&s), iterations(&s), print_level(&s));
        }
    }

    #[test]
    fn messages() {
        assert_eq!(
            finite("inf").unwrap_err(),
            "must be a finite number, got `inf`"
        );
        assert_eq!(
            finite("1e309").unwrap_err(),
            "must be a finite number, got `1e309`"
        );
        assert!(finite("x").unwrap_err().contains("not a number"));
        assert!(segments("100000").unwrap_err().contains("1..=320"));
        assert!(segments("-5").unwrap_err().contains("got -5"));
        assert!(print_level("6").is_err());
    }
}
