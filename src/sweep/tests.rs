//! Unit tests of the sweep's pure parts: expansion order, shards, folder names,
//! wildcards, the file's shape checks and the table's text.

use super::plan::{expand, expand_wildcards, ParamSet, Shard};
use super::spec::{parse, OrderedMap, SweepMode};
use super::table::{fmt_number, Row, Table};
use serde_json::{json, Value};
use std::path::Path;

fn grid(axes: &[(&str, Vec<Value>)]) -> SweepMode {
    SweepMode::Grid(OrderedMap(
        axes.iter()
            .map(|(k, v)| (k.to_string(), v.clone()))
            .collect(),
    ))
}

#[test]
fn a_grid_is_the_cartesian_product_with_the_first_parameter_slowest() {
    let sets = expand(&grid(&[
        ("a", vec![json!(1), json!(2)]),
        ("b", vec![json!("x"), json!("y"), json!("z")]),
    ]));
    let got: Vec<(usize, Value, Value)> = sets
        .iter()
        .map(|s| (s.index, s.params[0].1.clone(), s.params[1].1.clone()))
        .collect();
    let want: Vec<(usize, Value, Value)> =
        [(1, "x"), (1, "y"), (1, "z"), (2, "x"), (2, "y"), (2, "z")]
            .iter()
            .enumerate()
            .map(|(i, (a, b))| (i, json!(a), json!(b)))
            .collect();
    assert_eq!(got, want);
    assert!(sets
        .iter()
        .all(|s| s.params[0].0 == "a" && s.params[1].0 == "b"));
}

#[test]
fn a_list_keeps_its_sets_and_their_order() {
    let m = |pairs: &[(&str, f64)]| {
        OrderedMap(
            pairs
                .iter()
                .map(|(k, v)| (k.to_string(), json!(v)))
                .collect(),
        )
    };
    let sets = expand(&SweepMode::List(vec![
        m(&[("b", 1.0), ("a", 2.0)]),
        m(&[("c", 3.0)]),
    ]));
    assert_eq!(sets.len(), 2);
    assert_eq!(
        sets[0].params,
        vec![("b".into(), json!(1.0)), ("a".into(), json!(2.0))]
    );
    assert_eq!((sets[1].index, sets[1].params[0].0.as_str()), (1, "c"));
}

#[test]
fn shards_split_the_sets_into_disjoint_strides_that_cover_them_all() {
    for count in 1..5 {
        let mut seen = vec![0; 11];
        for i in 0..count {
            let sh = Shard::parse(&format!("{i}/{count}")).unwrap();
            for (k, n) in seen.iter_mut().enumerate() {
                if sh.takes(k) {
                    *n += 1;
                    assert_eq!(k % count, i);
                }
            }
        }
        assert!(seen.iter().all(|&n| n == 1), "{count} shards: {seen:?}");
    }
    for bad in ["2/2", "1/0", "x/2", "3", "-1/2"] {
        let e = Shard::parse(bad).unwrap_err().to_string();
        assert!(
            e.contains("--shard") && e.contains("e.g. --shard 0/4"),
            "{bad}: {e}"
        );
    }
}

#[test]
fn folder_names_carry_the_index_and_values_and_change_with_them() {
    let set = |index, v: Value| ParamSet {
        index,
        params: vec![
            ("materials.*.mu".into(), v),
            ("physics.integrator".into(), json!("Verlet")),
        ],
    };
    let a = set(3, json!(0.05)).folder_name();
    assert!(a.starts_with("003_mu=0.05,integrator=Verlet_"), "{a}");
    assert_eq!(a, set(3, json!(0.05)).folder_name(), "not stable");
    assert_ne!(a, set(3, json!(0.5)).folder_name());
    assert_ne!(a, set(4, json!(0.05)).folder_name());
    let odd = ParamSet {
        index: 0,
        params: vec![("walls.0.pose".into(), json!({"a b": [1, "/"]}))],
    };
    let name = odd.folder_name();
    assert!(!name.contains(['/', ' ', '"', '{']), "{name}");
}

#[test]
fn a_star_expands_over_the_keys_of_a_map_and_a_bad_segment_is_named() {
    let tree =
        json!({"materials": {"a": {"mu": 1}, "b": {"mu": 2}}, "particles": {"Fill": {"count": 3}}});
    assert_eq!(
        expand_wildcards(&tree, "materials.*.mu").unwrap(),
        ["materials.a.mu", "materials.b.mu"]
    );
    assert_eq!(expand_wildcards(&tree, "seed").unwrap(), ["seed"]);
    let e = expand_wildcards(&tree, "materials.*.muu").unwrap_err();
    assert!(e.contains("no field `muu`"), "{e}");
    let e = expand_wildcards(&tree, "particles.count.*").unwrap_err();
    assert!(e.contains("no map"), "{e}");
}

#[test]
fn the_file_is_parsed_in_order_and_bad_shapes_are_refused() {
    let p = Path::new("s.ron");
    let s = parse(
        r#"Sweep(base: "b.ron", out: "o", jobs: 2, mode: Grid({"z": [1], "a": [2, 3]}))"#,
        p,
    )
    .unwrap();
    assert_eq!(s.jobs, 2);
    match &s.mode {
        SweepMode::Grid(g) => assert_eq!(
            g.0.iter().map(|(k, _)| k.as_str()).collect::<Vec<_>>(),
            ["z", "a"]
        ),
        other => panic!("{other:?}"),
    }
    let e = parse(
        r#"Sweep(base: "b", out: "o", mode: Grid({"a": [1], "a": [2]}))"#,
        p,
    )
    .unwrap_err();
    assert!(e.0.contains("given twice"), "{}", e.0);
    let e = parse(
        r#"Sweep(base: "b", out: "o", parallel: 2, mode: List([]))"#,
        p,
    )
    .unwrap_err();
    assert!(
        e.0.starts_with("s.ron:1:") && e.0.contains("parallel"),
        "{}",
        e.0
    );
}

#[test]
fn the_tables_quote_csv_cells_and_mark_missing_markdown_cells() {
    let t = Table {
        param_columns: vec!["materials.powder.mu".into()],
        metric_columns: vec!["bfe_mJ".into(), "se_mJ_per_g".into()],
        rows: vec![Row {
            index: 0,
            run: "000_mu=0.3,e=1_abc".into(),
            params: vec![Some(json!(0.3))],
            metrics: vec![Some(json!(733.41234)), None],
            wall_s: Some(12.25),
            status: "failed: x, \"y\"".into(),
        }],
    };
    let csv = t.to_csv();
    assert_eq!(
        csv,
        "index,run,materials.powder.mu,bfe_mJ,se_mJ_per_g,wall_s,status\n\
         0,\"000_mu=0.3,e=1_abc\",0.3,733.41234,,12.250,\"failed: x, \"\"y\"\"\"\n"
    );
    let md = t.to_markdown("n", "", "b.ron");
    assert!(
        md.contains("| 0 | 0.3 | 733.4 | — | 12.2 | failed: x, \"y\" |"),
        "{md}"
    );
    assert!(
        md.contains("| # | `materials.powder.mu` | BFE (mJ) | SE (mJ/g) | wall (s) | status |"),
        "{md}"
    );
}

#[test]
fn numbers_are_shown_to_four_significant_digits() {
    assert_eq!(fmt_number(733.41234), "733.4");
    assert_eq!(fmt_number(0.012345), "0.01235");
    assert_eq!(fmt_number(10134.0), "10134");
    assert_eq!(fmt_number(1.5e-7), "1.500e-7");
}

#[test]
fn a_sweep_without_metrics_tabulates_its_testers_headline_fields() {
    let p = Path::new("s.ron");
    let bare = parse(r#"Sweep(base: "b", out: "o", mode: List([{}]))"#, p).unwrap();
    let named = parse(
        r#"Sweep(base: "b", out: "o", metrics: ["steps"], mode: List([{}]))"#,
        p,
    )
    .unwrap();
    let scenario_of = |file: &str| {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenarios")
            .join(file);
        let loaded = crate::scenario::load(&path, &[]).unwrap();
        serde_json::to_value(&loaded.scenario).unwrap()
    };
    let hopper = scenario_of("hopper_quick.ron");
    let ft4 = scenario_of("ft4_quick.ron");
    let mut no_tester = hopper.clone();
    no_tester["tester"] = Value::Null;

    let got = bare.metrics_for(Some(&hopper));
    assert!(got.contains(&"hopper_rate_kg_s".to_string()), "{got:?}");
    assert!(!got.contains(&"bfe_mJ".to_string()), "{got:?}");
    assert_eq!(bare.metrics_for(Some(&ft4))[0], "bfe_mJ");
    assert_eq!(
        bare.metrics_for(Some(&no_tester)),
        super::spec::SCENE_METRICS.map(String::from)
    );
    assert_eq!(named.metrics_for(Some(&hopper)), ["steps"]);
}
