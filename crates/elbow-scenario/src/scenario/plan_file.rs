//! A plan read from a file: `kind = "tvlqr"`'s `trajectory = "DIR/trajectory.csv"`, the
//! `trajectory.csv` that `elbow plan` writes (`crate::plan_problem::trajectory_csv`).
//!
//! ```text
//! t,q1,q2,qd1,qd2,tau1,tau2[,gains...]     header: these seven names first, in this order
//! t_k = k dt                               rows equally spaced from t_0 = 0 (s)
//! x_k = (q1, q2, qd1, qd2)                 elbow's convention (rad, rad/s)
//! τ_k = (tau1, tau2)                       held over [t_k, t_{k+1}] (N·m); the last row's unused
//! ```
//! The gains columns, if any, are not read: `tvlqr` computes its own Riccati gains along the
//! states and torques, on the scenario's arm.

use elbow::{State, Vec2};

/// The columns a plan file begins with.
pub const COLUMNS: [&str; 7] = ["t", "q1", "q2", "qd1", "qd2", "tau1", "tau2"];

/// A plan's knots: `N + 1` states `dt` apart and the `N` torques held between them.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanFile {
    /// Knot spacing (s).
    pub dt: f64,
    /// `x_0 … x_N`.
    pub states: Vec<State>,
    /// `τ_0 … τ_{N−1}` (N·m).
    pub torques: Vec<Vec2>,
}

/// How far a row's time may be from `k dt`, relative to `dt` (the file's decimal `t`).
const TIME_TOLERANCE: f64 = 1e-6;

/// Parse a plan file's text. Errors are one line naming the line (1-based, the header is
/// line 1) and, for a bad field, its column (1-based) and name.
pub fn parse(text: &str) -> Result<PlanFile, String> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty());
    let Some((_, header)) = lines.next() else {
        return Err("the file is empty; give the trajectory.csv of `elbow plan`".into());
    };
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    if names.len() < COLUMNS.len() || names[..COLUMNS.len()] != COLUMNS {
        return Err(format!(
            "line 1: the header must begin {} (the trajectory.csv of `elbow plan`), not {header:?}",
            COLUMNS.join(",")
        ));
    }
    let mut rows: Vec<(usize, [f64; 7])> = Vec::new();
    for (line, text) in lines {
        rows.push((line, parse_row(line, text, names.len())?));
    }
    if rows.len() < 2 {
        return Err("the plan needs at least 2 rows (a start and one step)".into());
    }
    let dt = rows[1].1[0] - rows[0].1[0];
    if rows[0].1[0] != 0.0 || !(dt.is_finite() && dt > 0.0) {
        return Err(format!(
            "line {}, column 1 (t): the rows' times must start at 0 and increase",
            rows[if rows[0].1[0] != 0.0 { 0 } else { 1 }].0
        ));
    }
    for (k, (line, row)) in rows.iter().enumerate() {
        let expected = k as f64 * dt;
        if (row[0] - expected).abs() > TIME_TOLERANCE * dt {
            return Err(format!(
                "line {line}, column 1 (t): t = {} but the rows are {dt} s apart (expected {expected}): the knots must be equally spaced",
                row[0]
            ));
        }
    }
    let states = rows
        .iter()
        .map(|(_, r)| State::new([r[1], r[2]], [r[3], r[4]]))
        .collect();
    let torques = rows[..rows.len() - 1]
        .iter()
        .map(|(_, r)| [r[5], r[6]])
        .collect();
    Ok(PlanFile {
        dt,
        states,
        torques,
    })
}

/// The first seven fields of one row, each a finite number.
fn parse_row(line: usize, text: &str, width: usize) -> Result<[f64; 7], String> {
    let fields: Vec<&str> = text.split(',').map(str::trim).collect();
    if fields.len() != width {
        return Err(format!(
            "line {line}: {} fields, but the header has {width}",
            fields.len()
        ));
    }
    let mut row = [0.0; 7];
    for (c, slot) in row.iter_mut().enumerate() {
        match fields[c].parse::<f64>() {
            Ok(v) if v.is_finite() => *slot = v,
            _ => {
                return Err(format!(
                    "line {line}, column {} ({}): {:?} is not a finite number",
                    c + 1,
                    COLUMNS[c],
                    fields[c]
                ))
            }
        }
    }
    Ok(row)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    const GOOD: &str = "t,q1,q2,qd1,qd2,tau1,tau2,k1_q1\n\
        0.0,-1.5,0.0,0.0,0.0,0.5,0.0,1\n\
        0.01,-1.49,0.01,0.2,0.3,0.4,0.0,2\n\
        0.02,-1.48,0.02,0.3,0.4,0.0,0.0,0\n";

    #[test]
    fn reads_states_and_torques_of_each_row() {
        let p = parse(GOOD).unwrap();
        assert_eq!(p.dt, 0.01);
        assert_eq!(p.states.len(), 3);
        assert_eq!(p.torques, vec![[0.5, 0.0], [0.4, 0.0]]);
        assert_eq!(p.states[1], State::new([-1.49, 0.01], [0.2, 0.3]));
    }

    #[test]
    fn errors_name_the_line_and_column() {
        let bad = GOOD.replace("0.01,-1.49,0.01", "0.01,-1.49,x");
        assert_eq!(
            parse(&bad).unwrap_err(),
            "line 3, column 3 (q2): \"x\" is not a finite number"
        );
        let short = GOOD.replace("0.3,0.4,0.0,0.0,0", "0.3,0.4");
        assert!(parse(&short)
            .unwrap_err()
            .starts_with("line 4: 5 fields, but the header has 8"));
        let uneven = GOOD.replace("0.02,", "0.025,");
        assert!(parse(&uneven)
            .unwrap_err()
            .starts_with("line 4, column 1 (t): t = 0.025"));
        let header = GOOD.replace("qd1,qd2", "qd2,qd1");
        assert!(parse(&header)
            .unwrap_err()
            .starts_with("line 1: the header"));
        assert!(parse("").is_err() && parse(GOOD.lines().next().unwrap()).is_err());
    }
}
