//! The FMU's `documentation/index.html` (`fmu_controller::documentation()`, read in a
//! browser by the FMU's users) against the code it describes: the figures it quotes are
//! the code's constants and the variable table's start values, the kinds of bound and
//! the fallback it names are the code's, and the controller of an earlier round (v̇ = 0,
//! hard output bounds, 6 variables, a rate-limited step toward u_ss as the fallback) is
//! gone from it.

use fmu_controller::control::mpc::{
    DEFAULT_BAND_L1, DEFAULT_HARD_L1, HARD_BOUND_START, QP_ROWS, QP_VARIABLES, SAME_LEVEL, row_count, variable_count,
};
use fmu_controller::control::{
    ControllerParams, ModelParams, Mpc, MpcInput, MpcParams, PA_PER_BAR, SolverStatus, Strategy,
};

/// The page's HTML.
fn html() -> String {
    fmu_controller::documentation()
}

/// The page as a reader sees it: inline tags dropped, the others (paragraphs, table
/// cells) as a space, the entities it uses decoded, runs of whitespace (line breaks
/// included) as one space.
fn text() -> String {
    let html = html();
    let mut out = String::new();
    let mut rest = html.as_str();
    while let Some(open) = rest.find('<') {
        out.push_str(&rest[..open]);
        let close = open + rest[open..].find('>').expect("a closed tag");
        let name = rest[open + 1..close].trim_start_matches('/').split(' ').next().unwrap_or("");
        if !matches!(name, "code" | "sub" | "sup") {
            out.push(' ');
        }
        rest = &rest[close + 1..];
    }
    out.push_str(rest);
    let decoded = out
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&#8776;", "≈")
        .replace("&#181;", "µ")
        .replace("&amp;", "&");
    decoded.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// The prose and equations before the generated variable table.
fn prose() -> String {
    let t = text();
    let end = t.find("Variables name vr causality").expect("the variable table");
    t[..end].to_owned()
}

/// The start value of variable `name` in the page's variable table.
fn start(name: &str) -> String {
    let html = html();
    let key = format!("<tr><td><code>{name}</code></td>");
    let at = html.find(&key).unwrap_or_else(|| panic!("{name} is not in the variable table"));
    let row = &html[at..at + html[at..].find("</tr>").unwrap()];
    // name, vr, causality, variability, type, unit, start, description
    let cells: Vec<&str> = row.split("</td><td>").collect();
    cells[6].to_owned()
}

fn start_number(name: &str) -> f64 {
    start(name).parse().unwrap_or_else(|e| panic!("start of {name}: {e}"))
}

fn assert_says(prose: &str, phrase: &str) {
    assert!(prose.contains(phrase), "the documentation does not say \"{phrase}\":\n{prose}");
}

/// Every "N variables" and "N rows" on the page is the QP's size: the constants, which
/// are the size at the horizons the FMU starts with and the MPC's defaults.
#[test]
fn the_qp_size_is_the_codes() {
    let (hp, hc) = (start_number("prediction_horizon") as usize, start_number("control_horizon") as usize);
    let defaults = MpcParams::default();
    assert_eq!((hp, hc), (defaults.prediction_horizon, defaults.control_horizon));
    assert_eq!((variable_count(hc), row_count(hp, hc)), (QP_VARIABLES, QP_ROWS));
    let mpc = Mpc::new(defaults, ModelParams::default(), 1e-3).unwrap();
    assert_eq!((mpc.variable_count(), mpc.constraint_count()), (QP_VARIABLES, QP_ROWS));

    let prose = prose();
    assert_says(&prose, &format!("H_p = {hp}"));
    assert_says(&prose, &format!("H_c = {hc}"));
    assert_says(&prose, &format!("{QP_VARIABLES} variables (H_c + 2)"));
    assert_says(&prose, &format!("{QP_ROWS} rows (4 H_c + 4 H_p + 2)"));
    assert_says(&prose, &format!("The QP ({QP_VARIABLES} variables, {QP_ROWS} rows)"));
    let words: Vec<&str> = prose.split(' ').collect();
    for pair in words.windows(2) {
        let figure = pair[0].trim_start_matches('(');
        if let Ok(n) = figure.parse::<usize>() {
            match pair[1].trim_end_matches([',', ')', '.']) {
                "variables" => assert_eq!(n, QP_VARIABLES, "the page says {n} variables"),
                "rows" => assert_eq!(n, QP_ROWS, "the page says {n} rows"),
                _ => {}
            }
        }
    }
}

/// The sample time and the default strategy are the variable table's, and the
/// controller's defaults.
#[test]
fn the_defaults_are_the_codes() {
    let prose = prose();
    let ts = start_number("sample_time");
    assert_eq!(ts, ControllerParams::default().sample_time);
    assert_says(&prose, &format!("every sample_time (default {} ms)", ts * 1e3));
    let strategy = Strategy::ALL[start_number("strategy") as usize - 1];
    assert_says(&prose, &format!("The default strategy is {}.", strategy.name()));
}

/// The prediction uses the observer's acceleration and the compliance factor c, with
/// the value the model gives.
#[test]
fn the_prediction_model_is_the_codes() {
    let prose = prose();
    assert_says(&prose, "dv_p/dt = a (a: the observer's acceleration estimate");
    assert_says(&prose, "dp_L/dt = c beta_e/V_1 (A_p v_p - D_p u/60 - C_t p_L) + d");
    assert_says(&prose, "c = 1 / (1 + beta_e A_p^2 / (V_1 K))");
    let c = ModelParams::default().compliance_factor(0.02);
    assert_says(&prose, &format!("compliance factor c (about {c:.2} with the defaults at x_p = 20 mm)"));
}

/// Only the speed and rate limits are hard; every pressure bound carries its slack, the
/// hard ones with the exact penalty of the code's weight, from the code's first bounded
/// point and at the code's "same level". And the code agrees: a bound that cannot be met
/// leaves a QP that is solved, with the hard slack taking up what the limits leave.
#[test]
fn the_bounds_are_soft_as_in_the_code() {
    let prose = prose();
    assert_eq!(prose.matches("(hard)").count(), 1, "one line of hard constraints");
    assert_says(&prose, "speed_min <= u_j <= speed_max, |Delta u_j| <= rate_limit (hard)");
    assert_says(&prose, "band_lower r_i - eps_b <= p_i <= band_upper r_i + eps_b (soft)");
    assert_says(&prose, &format!("p_i <= hard_upper r_i + eps_h for i >= {HARD_BOUND_START} (soft, exact penalty)"));
    assert_says(&prose, &format!("p_i >= hard_lower r_i - eps_h once the pressure has entered the band, for i >= {HARD_BOUND_START}"));
    assert_says(&prose, &format!("where r_i is within {} % of the current reference (soft, exact penalty)", SAME_LEVEL * 100.0));
    assert_says(&prose, &format!("The hard bounds start at i = {HARD_BOUND_START}"));
    assert_says(&prose, &format!("lambda_h = weight_hard ({DEFAULT_HARD_L1:e} per bar)"));
    assert_says(&prose, &format!("lambda_b = weight_band_l1 ({DEFAULT_BAND_L1} per bar)"));
    assert_eq!((start_number("weight_hard"), start_number("weight_band_l1")), (DEFAULT_HARD_L1, DEFAULT_BAND_L1));
    assert_says(&prose, "Only the speed and rate limits are hard, so the QP is always feasible.");

    // In the band at 50 bar with p_ref = 100 bar: p ≥ 95 bar is out of reach in 30 ms.
    let mut mpc = Mpc::new(MpcParams::default(), ModelParams::default(), 1e-3).unwrap();
    let out = mpc.solve(&MpcInput {
        x_p: 0.02,
        v_p: 0.02,
        p_l: 50.0 * PA_PER_BAR,
        disturbance: 0.0,
        acceleration: 0.0,
        u_prev: 900.0,
        p_ref: 100.0 * PA_PER_BAR,
        reference_rate: 0.0,
        in_band: true,
    });
    assert_eq!(out.status, SolverStatus::Solved);
    assert!(mpc.slacks().1 > 0.0, "hard slack {:?}", mpc.slacks());
}

/// When both solvers fail, the page names the fallback the code has: the PID law (the
/// `pid` strategy's), bumpless, with the status code the code reports.
#[test]
fn the_fallback_is_the_codes() {
    let prose = prose();
    assert_says(&prose, "If neither solver finds a solution, the PID law below takes over");
    assert_says(&prose, "without a bump");
    assert_says(&prose, &format!("solver_status reports {}", SolverStatus::Fallback.code()));
    assert_says(&prose, &format!("It is the {} strategy, and the fallback of the MPC strategies.", Strategy::Pid.name()));
    assert_says(&prose, "qp_solver = clarabel uses Clarabel alone");
}

/// What the page said of the first round's controller, and is no longer true.
#[test]
fn the_stale_descriptions_are_gone() {
    let prose = prose();
    for stale in [
        "dv_p/dt = 0",
        "6 variables",
        "140 rows",
        "(the cushion moves with the slide over the horizon)",
        "hard_upper p_ref (hard)",
        "toward u_ss",
        "by at most the rate limit",
        "other than by proving the QP infeasible",
        "epsilon]",
        "rho epsilon^2",
    ] {
        assert!(!prose.contains(stale), "the documentation still says \"{stale}\"");
    }
}
