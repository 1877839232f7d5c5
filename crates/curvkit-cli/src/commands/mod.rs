//! One module per subcommand. Each exposes an `Args` struct (clap derive) and a `run` function
//! returning `Result<(), Failure>`.

pub mod convert;
pub mod curvature;
pub mod detect;
pub mod normals;
pub mod reinit;
pub mod render;
pub mod shape;
pub mod validate;

use curvkit::Vec3;

/// Parses `X,Y,Z` (commas or spaces) into a vector, for clap.
pub fn parse_vec3(text: &str) -> Result<Vec3, String> {
    let v = parse_numbers(text, 3)?;
    Ok(Vec3::new(v[0], v[1], v[2]))
}

/// Parses `X,Y` into a pair, for clap.
pub fn parse_vec2(text: &str) -> Result<[f64; 2], String> {
    let v = parse_numbers(text, 2)?;
    Ok([v[0], v[1]])
}

fn parse_numbers(text: &str, n: usize) -> Result<Vec<f64>, String> {
    let values: Vec<f64> = text
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.parse::<f64>()
                .map_err(|_| format!("`{s}` is not a number"))
        })
        .collect::<Result<_, _>>()?;
    if values.len() != n {
        return Err(format!(
            "expected {n} comma-separated numbers, got {}",
            values.len()
        ));
    }
    if values.iter().any(|v| !v.is_finite()) {
        return Err("values must be finite".into());
    }
    Ok(values)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vectors_parse_with_commas_or_spaces_and_reject_junk() {
        assert_eq!(parse_vec3("1,-2.5, 3").unwrap(), Vec3::new(1.0, -2.5, 3.0));
        assert_eq!(parse_vec2("0 1").unwrap(), [0.0, 1.0]);
        assert!(parse_vec3("1,2").unwrap_err().contains("expected 3"));
        assert!(parse_vec3("1,x,2").unwrap_err().contains("`x`"));
        assert!(parse_vec3("1,inf,2").is_err());
    }
}
