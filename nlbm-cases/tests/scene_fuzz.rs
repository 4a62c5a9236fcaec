//! Property tests of the scene reader: arbitrary text and arbitrary
//! valid-looking scenes never make it panic, and every rejection is a
//! message of the form `FILE:LINE: ...`. Bounded (a few hundred cases of
//! small lattices) so that it runs in seconds.

use nlbm_cases::scene::Scene;
use proptest::prelude::*;

/// Memory limit of the built scenes [bytes]: a few thousand particles, so
/// that building stays fast.
const LIMIT: u128 = 2_000_000;

fn check(text: &str) {
    match Scene::parse("fuzz.toml", text) {
        Ok(scene) => {
            // a scene written reads back, and writes the same text again
            let written = scene.to_toml();
            let back =
                Scene::parse("fuzz.toml", &written).unwrap_or_else(|e| panic!("{e}\n{written}"));
            assert_eq!(back.to_toml(), written);
            if let Err(e) = scene.build(LIMIT) {
                assert!(e.to_string().starts_with("fuzz.toml:"), "{e}");
            }
        }
        Err(e) => assert!(e.to_string().starts_with("fuzz.toml:"), "{e}"),
    }
}

/// A number, sometimes out of range or not finite, as TOML text.
fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        (-1.0e-2f64..0.1).prop_map(|x| format!("{x:e}")),
        (0usize..6).prop_map(|k| ["0", "-1", "nan", "inf", "1e400", "\"x\""][k].to_string()),
        (1e-3f64..0.02).prop_map(|x| format!("{x:?}")),
    ]
}

fn vector(d: usize) -> impl Strategy<Value = String> {
    prop::collection::vec(number(), d..=d).prop_map(|v| format!("[{}]", v.join(", ")))
}

prop_compose! {
    fn scene()(
        dim in prop_oneof![Just(2usize), Just(3usize)],
        spacing in prop_oneof![Just("1e-3".to_string()), Just("2e-3".to_string()), number()],
        nx in 1usize..12, ny in 1usize..8, nz in 1usize..5,
        nu in prop_oneof![(-1.2f64..0.6).prop_map(|x| format!("{x}")), number()],
        key in prop_oneof![Just("fix"), Just("fixx"), Just("displacement"), Just("rate"), Just("traction")],
        face in prop_oneof![Just("x_min"), Just("y_max"), Just("z_min"), Just("w_min")],
        c2 in vector(2), c3 in vector(3),
        r in number(),
        with_hole in any::<bool>(), with_crack in any::<bool>(), with_gc in any::<bool>(),
        inc in 0usize..4,
        with_zone in any::<bool>(), preload in prop::option::of(number()),
        cut in prop::option::of((vector(2), vector(3))),
    ) -> String {
        let a = 1e-3;
        let ext = if dim == 2 {
            format!("[{:?}, {:?}]", nx as f64 * a, ny as f64 * a)
        } else {
            format!("[{:?}, {:?}, {:?}]", nx as f64 * a, ny as f64 * a, nz as f64 * a)
        };
        let c = if dim == 2 { &c2 } else { &c3 };
        let plane = if dim == 2 { "plane = \"stress\"\nthickness = 1e-3\n" } else { "" };
        let mut s = format!(
            "[lattice]\ndim = {dim}\nspacing = {spacing}\nextent = {ext}\n{plane}\n\
             [material]\nyoungs_modulus = 70e9\npoisson_ratio = {nu}\ndensity = 2700\n"
        );
        if with_gc {
            s += "fracture_energy = 100.0\n";
        }
        if with_hole {
            let shape = if dim == 2 { "circle" } else { "sphere" };
            s += &format!("\n[[remove]]\nshape = \"{shape}\"\ncenter = {c}\nradius = {r}\n");
        }
        if let Some((n2, n3)) = &cut {
            let n = if dim == 2 { n2 } else { n3 };
            s += &format!("\n[[remove]]\nshape = \"half_space\"\npoint = {c}\nnormal = {n}\n");
        }
        if with_crack {
            if dim == 2 {
                s += &format!("\n[[crack]]\nshape = \"segment\"\nstart = {c}\nend = [0.005, 0.004]\n");
            } else {
                s += &format!("\n[[crack]]\nshape = \"parallelogram\"\ncorner = {c}\nedge_a = [0.01, 0.0, 0.0]\nedge_b = [0.0, 0.0, 0.01]\n");
            }
        }
        if with_zone {
            s += &format!("\n[[unbreakable]]\nselect = {{ center = {c}, radius = {r} }}\n");
        }
        s += "\n[[boundary]]\nselect = { face = \"x_min\" }\nfix = [\"x\", \"y\"]\n";
        let value = match key {
            "fix" | "fixx" => "[\"y\"]".to_string(),
            "traction" => c.clone(),
            _ => "{ y = 1e-6 }".to_string(),
        };
        s += &format!("\n[[boundary]]\nselect = {{ face = \"{face}\" }}\n{key} = {value}\n");
        if key == "rate" || inc > 0 {
            s += &format!("\n[loading]\nscheme = \"quasi_static\"\nincrements = {inc}\n");
            if let Some(f) = &preload {
                s += &format!("preload_fraction = {f}\n");
            }
        }
        s
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,300}") {
        check(&text);
    }

    #[test]
    fn arbitrary_toml_like_text_never_panics(
        lines in prop::collection::vec(
            prop_oneof![
                Just("[lattice]".to_string()),
                Just("[material]".to_string()),
                Just("[[boundary]]".to_string()),
                Just("[[remove]]".to_string()),
                Just("[loading]".to_string()),
                Just("[[unbreakable]]".to_string()),
                "[a-z_]{1,16} = [-0-9.e]{1,8}",
                "[a-z_]{1,16} = \"[a-z_]{0,8}\"",
                "[a-z_]{1,12} = \\[[-0-9., ]{0,20}\\]",
                "select = \\{ [a-z]{1,8} = \"[a-z_]{1,6}\" \\}",
            ],
            0..24,
        )
    ) {
        check(&lines.join("\n"));
    }

    #[test]
    fn valid_looking_scenes_never_panic(text in scene()) {
        check(&text);
    }
}
