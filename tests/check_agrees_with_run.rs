//! `check` refuses what `run` refuses before stepping, with the same message (issue 18,
//! item 1; the cases so far: a fill region that cannot hold its count), and its numbers
//! stay short whatever the input (a typo such as dt = 1e300 s is printed in engineering
//! form, never as hundreds of digits).

use std::process::Command;

fn powdersim(args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_powdersim"))
        .args(args)
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    (out.status.success(), text)
}

/// The line holding `key`, from "error: " on.
fn error_line(text: &str, key: &str) -> Option<String> {
    text.lines().find(|l| l.contains(key)).map(|l| {
        l[l.find("error: ").map_or(0, |i| i + 7)..]
            .trim()
            .to_string()
    })
}

#[test]
fn check_and_run_refuse_an_overfull_fill_alike() {
    let scenario =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/fill_quick.ron");
    let scenario = scenario.to_str().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let out = out.to_str().unwrap();
    let cases = [(
        "particles.Fill.count=1000000000000",
        "particles.Fill: the fill region holds at most",
    )];
    for (set, key) in cases {
        let (ok_check, check) = powdersim(&["check", scenario, "--set", set]);
        let (ok_run, run) = powdersim(&["run", scenario, "--quiet", "--out", out, "--set", set]);
        assert!(!ok_check, "check accepted --set {set}:\n{check}");
        assert!(!ok_run, "run accepted --set {set}:\n{run}");
        let (a, b) = (error_line(&check, key), error_line(&run, key));
        assert!(a.is_some(), "check's output lacks {key:?}:\n{check}");
        assert_eq!(a, b, "--set {set}: check and run word it differently");
    }
    // and a good scenario passes check
    let (ok, text) = powdersim(&["check", scenario]);
    assert!(ok, "{text}");
}

#[test]
fn a_huge_time_step_is_reported_without_hundreds_of_digits() {
    let scenario =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/fill_quick.ron");
    let scenario = scenario.to_str().unwrap();
    for set in [
        "time.dt.Fixed=1e300",
        "time.dt.Fixed=1e-300",
        "particles.Fill.count=1000000000000",
    ] {
        let (_, text) = powdersim(&["check", scenario, "--set", set]);
        let longest = text
            .split(|c: char| !c.is_ascii_digit())
            .map(str::len)
            .max()
            .unwrap_or(0);
        // a count is printed whole: 10^12 particles is 13 digits
        assert!(
            longest <= 16,
            "--set {set}: a run of {longest} digits in\n{text}"
        );
        assert!(text.contains("dt"), "{text}");
    }
}
