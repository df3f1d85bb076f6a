//! `enap eval --monitor SPEC`: violations counted per property in the JSON and text reports;
//! a spec the monitor cannot check exits 2 naming the file and line.

mod support;

use support::{output_text, root, run_enap_in};

#[test]
fn the_expert_keeps_its_spec_and_a_false_property_is_counted() {
    let args = ["eval", "--task", "grasp-retry", "--policy", "expert", "--episodes", "6", "--seed", "3"];
    let spec = "specs/grasp_retry_rollouts.spec";
    let (code, out, err) = run_enap_in(root(), &[&args[..], &["--monitor", spec, "--json"]].concat());
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["monitor"]["spec"], spec);
    let props = v["monitor"]["properties"].as_array().unwrap();
    let names: Vec<&str> = props.iter().map(|p| p["property"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        [
            "regrasp_after_slip",
            "lift_before_carry",
            "carry_before_retreat",
            "no_reach_after_carry",
            "success_in_retreat",
            "never_slips_to_reach"
        ]
    );
    for p in &props[..5] {
        assert_eq!((p["violations"].as_u64(), &p["first_episode"]), (Some(0), &serde_json::Value::Null), "{p}");
    }
    // The count the unit test in src/robot/monitor.rs computes independently from the phases.
    let slips = props[5]["violations"].as_u64().unwrap();
    let (code, text, _) = run_enap_in(root(), &[&args[..], &["--monitor", spec]].concat());
    assert_eq!(code, 0);
    assert!(text.contains(&format!("never_slips_to_reach         violated in {slips:>5} of 6 episodes")), "{text}");
    assert!(text.contains("regrasp_after_slip           violated in     0 of 6 episodes\n"), "{text}");
}

#[test]
fn specs_the_monitor_cannot_check_exit_2() {
    let dir = support::TempDir::new("monitor_bad");
    let bad = dir.write("bad.spec", "# a comment\nok: ltlf: G !carry\nlive: ltl: F carry\n");
    let unknown = dir.write("unknown.spec", "x: ltlf: G !lifted\n");
    for (spec, want) in [(bad.as_str(), "bad.spec:3"), (unknown.as_str(), "\"lifted\"")] {
        let o = support::run_enap(&[
            "eval",
            "--task",
            "grasp-retry",
            "--policy",
            "expert",
            "--episodes",
            "1",
            "--monitor",
            spec,
        ]);
        let (_, err) = output_text(&o);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains(want) && !err.contains("panicked"), "{err}");
    }
}
