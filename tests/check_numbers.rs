//! Numbers in `check`'s report and messages stay short whatever the input: a typo such
//! as dt = 1e300 s is printed in engineering form, never as hundreds of digits.

use std::process::Command;

#[test]
fn a_huge_time_step_is_reported_without_hundreds_of_digits() {
    let scenario =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/fill_quick.ron");
    for set in [
        "time.dt.Fixed=1e300",
        "time.dt.Fixed=1e-300",
        "particles.Fill.count=1000000000000",
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_powdersim"))
            .arg("check")
            .arg(&scenario)
            .args(["--set", set])
            .output()
            .unwrap();
        let text = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        let longest = text
            .split(|c: char| !c.is_ascii_digit())
            .map(str::len)
            .max()
            .unwrap_or(0);
        assert!(
            longest <= 16, // a count is printed whole: 10^12 particles is 13 digits
            "--set {set}: a run of {longest} digits in\n{text}"
        );
        assert!(text.contains("dt"), "{text}");
    }
}
