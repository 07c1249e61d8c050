//! The native policy: forward pass against an independent f64 reference, and every
//! malformed-file error naming the tensor and shape.

use std::collections::HashMap;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use safetensors::tensor::{serialize, TensorView};
use safetensors::Dtype;
use silp_env::{EnvError, NativePolicy};

/// A random actor as (name, shape, values), torch's state_dict layout.
fn random_actor(hidden: &[usize], sac: bool, seed: u64) -> Vec<(String, Vec<usize>, Vec<f32>)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::new();
    let mut prev = 15;
    let mut layer = |name: String, o: usize, i: usize, out: &mut Vec<_>| {
        let s = 1.0 / (i as f32).sqrt();
        out.push((
            format!("{name}.weight"),
            vec![o, i],
            (0..o * i).map(|_| rng.random_range(-s..s)).collect(),
        ));
        out.push((
            format!("{name}.bias"),
            vec![o],
            (0..o).map(|_| rng.random_range(-s..s)).collect(),
        ));
    };
    for (k, &h) in hidden.iter().enumerate() {
        layer(format!("body.{}", 2 * k), h, prev, &mut out);
        prev = h;
    }
    layer("mu".into(), 3, prev, &mut out);
    if sac {
        layer("log_std".into(), 3, prev, &mut out);
    }
    out
}

fn to_file(tensors: &[(String, Vec<usize>, Vec<f32>)], meta: &[(&str, &str)]) -> Vec<u8> {
    let bytes: Vec<Vec<u8>> = tensors
        .iter()
        .map(|(_, _, v)| v.iter().flat_map(|x| x.to_le_bytes()).collect())
        .collect();
    let views: Vec<(String, TensorView<'_>)> = tensors
        .iter()
        .zip(&bytes)
        .map(|((n, s, _), b)| {
            (
                n.clone(),
                TensorView::new(Dtype::F32, s.clone(), b).unwrap(),
            )
        })
        .collect();
    let meta: HashMap<String, String> = meta
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    serialize(views, Some(meta)).unwrap()
}

/// Plain f64 forward pass: ReLU MLP, tanh of `mu`.
fn reference(tensors: &[(String, Vec<usize>, Vec<f32>)], obs: &[f64]) -> [f64; 3] {
    let get = |n: &str| tensors.iter().find(|t| t.0 == n).unwrap();
    let mut x: Vec<f64> = obs.iter().map(|&v| f64::from(v as f32)).collect();
    let mut k = 0;
    loop {
        let name = if tensors.iter().any(|t| t.0 == format!("body.{k}.weight")) {
            format!("body.{k}")
        } else {
            "mu".into()
        };
        let (w, b) = (get(&format!("{name}.weight")), get(&format!("{name}.bias")));
        let (o, i) = (w.1[0], w.1[1]);
        let y: Vec<f64> = (0..o)
            .map(|r| {
                (0..i)
                    .map(|c| f64::from(w.2[r * i + c]) * x[c])
                    .sum::<f64>()
                    + f64::from(b.2[r])
            })
            .collect();
        if name == "mu" {
            return [y[0].tanh(), y[1].tanh(), y[2].tanh()];
        }
        x = y.into_iter().map(|v| v.max(0.0)).collect();
        k += 2;
    }
}

fn random_obs(rng: &mut ChaCha8Rng) -> Vec<f64> {
    (0..15).map(|_| rng.random_range(-2.0..2.0)).collect()
}

#[test]
fn forward_matches_f64_reference_for_several_architectures() {
    for (hidden, sac, meta_hidden) in [
        (vec![512, 256, 64], true, "[512, 256, 64]"),
        (vec![256, 256], false, "[256, 256]"),
        (vec![37, 5], true, "[37, 5]"), // sizes that are not multiples of the SIMD width
    ] {
        let t = random_actor(&hidden, sac, 3);
        let algo = if sac { "\"sac\"" } else { "\"ddpg\"" };
        let file = to_file(
            &t,
            &[
                ("hidden", meta_hidden),
                ("algo", algo),
                ("obs_dim", "15"),
                ("act_dim", "3"),
            ],
        );
        let mut p = NativePolicy::from_bytes(&file, "test").unwrap();
        assert_eq!(p.hidden(), hidden.as_slice());
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let mut worst = 0.0f64;
        for _ in 0..200 {
            let o = random_obs(&mut rng);
            let a = p.act(&o).unwrap();
            let r = reference(&t, &o);
            for k in 0..3 {
                worst = worst.max((a[k] - r[k]).abs());
            }
        }
        assert!(
            worst < 1e-5,
            "{hidden:?}: max |native - f64 reference| = {worst}"
        );
    }
}

#[test]
fn batch_equals_single_and_is_deterministic() {
    let t = random_actor(&[64, 32], true, 4);
    let file = to_file(&t, &[("hidden", "[64, 32]"), ("algo", "\"sac\"")]);
    let mut p = NativePolicy::from_bytes(&file, "test").unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let obs: Vec<f64> = (0..10).flat_map(|_| random_obs(&mut rng)).collect();
    let mut out = vec![0.0; 30];
    p.act_batch(&obs, &mut out).unwrap();
    for i in 0..10 {
        assert_eq!(
            &out[3 * i..3 * i + 3],
            &p.act(&obs[15 * i..15 * i + 15]).unwrap()
        );
    }
}

fn format_error(file: &[u8]) -> (Option<String>, String) {
    match NativePolicy::from_bytes(file, "bad.safetensors") {
        Err(EnvError::PolicyFormat { tensor, reason, .. }) => (tensor, reason),
        other => panic!("expected PolicyFormat, got {other:?}"),
    }
}

#[test]
fn malformed_files_name_the_tensor_and_expected_shape() {
    let meta = [("hidden", "[64, 32]"), ("algo", "\"sac\"")];
    let good = random_actor(&[64, 32], true, 5);

    let mut wrong_shape = good.clone();
    wrong_shape[2] = ("body.2.weight".into(), vec![32, 63], vec![0.0; 32 * 63]);
    let (tensor, reason) = format_error(&to_file(&wrong_shape, &meta));
    assert_eq!(tensor.as_deref(), Some("body.2.weight"));
    assert!(
        reason.contains("[32, 63]") && reason.contains("expected [32, 64]"),
        "{reason}"
    );

    let missing: Vec<_> = good.iter().filter(|t| t.0 != "mu.bias").cloned().collect();
    let (tensor, reason) = format_error(&to_file(&missing, &meta));
    assert_eq!(tensor.as_deref(), Some("mu.bias"));
    assert!(reason.contains("[3]"), "{reason}");

    let mut extra = good.clone();
    extra.push(("q.0.weight".into(), vec![2], vec![0.0; 2]));
    let (tensor, _) = format_error(&to_file(&extra, &meta));
    assert_eq!(tensor.as_deref(), Some("q.0.weight"));

    let mut nan = good.clone();
    nan[0].2[7] = f32::NAN;
    let (tensor, reason) = format_error(&to_file(&nan, &meta));
    assert_eq!(tensor.as_deref(), Some("body.0.weight"));
    assert!(reason.contains("non-finite"), "{reason}");

    let (_, reason) = format_error(&to_file(&good, &[("algo", "\"sac\"")]));
    assert!(reason.contains("'hidden'"), "{reason}");
    let (_, reason) = format_error(&to_file(&good, &[("hidden", "[64, 32]")]));
    assert!(reason.contains("'algo'"), "{reason}");
    let (_, reason) = format_error(&to_file(
        &good,
        &[
            ("hidden", "[64, 32]"),
            ("algo", "\"sac\""),
            ("obs_dim", "12"),
        ],
    ));
    assert!(reason.contains("obs_dim 12"), "{reason}");
    let (_, reason) = format_error(b"definitely not safetensors");
    assert!(reason.contains("not a safetensors file"), "{reason}");

    assert!(matches!(
        NativePolicy::load("/no/such/actor.safetensors"),
        Err(EnvError::PolicyNotFound { .. })
    ));
}

#[test]
fn bad_observations_are_errors() {
    let file = to_file(
        &random_actor(&[16], false, 6),
        &[("hidden", "[16]"), ("algo", "\"ddpg\"")],
    );
    let mut p = NativePolicy::from_bytes(&file, "t").unwrap();
    assert!(matches!(
        p.act(&[0.0; 14]),
        Err(EnvError::WrongLength { .. })
    ));
    let mut o = [0.0; 15];
    o[4] = f64::NAN;
    assert!(matches!(p.act(&o), Err(EnvError::InvalidState { .. })));
}

mod fuzz {
    //! The actor loader on corrupted files: a named error or a policy whose actions are
    //! finite and in bounds, never a panic.
    use proptest::prelude::*;
    use silp_env::NativePolicy;

    fn valid_file() -> Vec<u8> {
        super::to_file(
            &super::random_actor(&[8, 4], true, 3),
            &[("algo", "\"sac\""), ("hidden", "[8, 4]")],
        )
    }

    fn check(bytes: &[u8]) -> Result<(), TestCaseError> {
        if let Ok(mut p) = NativePolicy::from_bytes(bytes, "fuzz.safetensors") {
            if let Ok(out) = p.act(&[0.1; 15]) {
                prop_assert!(
                    out.iter().all(|a| a.is_finite() && a.abs() <= 1.0),
                    "{out:?}"
                );
            }
        }
        Ok(())
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(400))]
        #[test]
        fn corrupted_actor_files_fail_cleanly(edits in prop::collection::vec((any::<usize>(), any::<u8>()), 1..8), cut in any::<usize>()) {
            let mut bytes = valid_file();
            for (at, b) in edits {
                let i = at % bytes.len();
                bytes[i] = b;
            }
            check(&bytes)?;
            let keep = cut % (bytes.len() + 1);
            check(&bytes[..keep])?;
        }

        #[test]
        fn header_edits_fail_cleanly(at in 8usize..200, text in "[\\[\\]{}:,\"0-9a-zA-Z_. -]{0,12}") {
            let mut bytes = valid_file();
            let end = (at + text.len()).min(bytes.len());
            let at = at.min(end);
            bytes.splice(at..end, text.bytes());
            check(&bytes)?;
        }

        #[test]
        fn arbitrary_bytes_fail_cleanly(bytes in prop::collection::vec(any::<u8>(), 0..300)) {
            check(&bytes)?;
        }
    }
}
