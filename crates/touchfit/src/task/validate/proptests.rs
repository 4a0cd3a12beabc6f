//! Property tests of the task reader.

use super::*;
use proptest::prelude::*;

const CRADLE: &str = include_str!("../../../../../tasks/cradle.toml");

fn load(text: &str) -> Result<LoadedTask, TaskError> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tasks");
    LoadedTask::from_toml_str(text, "cradle.toml", &dir)
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 64,
        rng_seed: proptest::test_runner::RngSeed::Fixed(18),
        ..ProptestConfig::default()
    })]

    #[test]
    fn spliced_task_text_never_panics(
        at in 0..CRADLE.len(),
        len in 0usize..40,
        junk in "[ -~\n]{0,30}",
    ) {
        let (a, b) = (at, (at + len).min(CRADLE.len()));
        if CRADLE.is_char_boundary(a) && CRADLE.is_char_boundary(b) {
            let text = format!("{}{junk}{}", &CRADLE[..a], &CRADLE[b..]);
            let _ = load(&text);
        }
    }

    #[test]
    fn a_changed_number_is_accepted_or_named(
        k in 0usize..200,
        v in prop_oneof![
            Just(f64::NAN), Just(f64::INFINITY), Just(-1e308), Just(1e308), Just(0.0),
            -10.0..10.0f64, -1e-300..1e-300f64,
        ],
    ) {
        // The k-th `= <number>` of the file.
        let mut spots = CRADLE.match_indices("= ").filter_map(|(i, _)| {
            let rest = &CRADLE[i + 2..];
            let end = rest.find(|c: char| c.is_whitespace()).unwrap_or(rest.len());
            rest[..end].parse::<f64>().ok().map(|_| (i + 2, i + 2 + end))
        });
        if let Some((a, b)) = spots.nth(k % 40) {
            // TOML spells the special values in lower case.
            let lit = if v.is_nan() {
                "nan".to_string()
            } else if v.is_infinite() {
                (if v > 0.0 { "inf" } else { "-inf" }).to_string()
            } else {
                format!("{v:?}")
            };
            let text = format!("{}{lit}{}", &CRADLE[..a], &CRADLE[b..]);
            if let Err(e) = load(&text) {
                let s = e.to_string();
                prop_assert!(s.contains("cradle.toml") && !s.contains('\n'), "{s}");
            }
        }
    }
}
