//! TrackletNet tests: shapes, gradients, model files, scoring and a tiny training run.

use std::collections::HashMap;

use tnt_nn::burn::tensor::{Device, Gradients, Tensor, TensorData};
use tnt_nn::*;

fn tensors(batch: &PairBatch, device: &Device) -> (Tensor<3>, Tensor<3>) {
    (
        Tensor::from_data(
            TensorData::new(batch.features.clone(), [batch.b, batch.rows, batch.t]),
            device,
        ),
        Tensor::from_data(
            TensorData::new(batch.masks.clone(), [batch.b, 2, batch.t]),
            device,
        ),
    )
}

fn logits(model: &TrackletNet, batch: &PairBatch) -> Vec<f32> {
    let (f, m) = tensors(batch, &cpu_device());
    model.forward(f, m).into_data().try_to_vec::<f32>().unwrap()
}

/// A tiny network exercising every code path (two kernels incl. an even one, appearance rows).
fn tiny(d: usize, shared: bool, mean_after: usize) -> TrackletNetConfig {
    TrackletNetConfig {
        appearance_rows: d,
        window: 16,
        kernels: vec![2, 3],
        channels: [3, 4, 2],
        fc: vec![5],
        dropout: 0.0,
        shared_location_branch: shared,
        appearance_mean_after: mean_after,
        init: Init::He,
        appearance_input: 0,
        relative_rows: false,
        link_prior: 0.0,
    }
}

fn max_diff(a: &[f32], b: &[f32]) -> f32 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max)
}

#[test]
fn output_shapes_paper_and_fast() {
    let dev = cpu_device();
    for cfg in [
        TrackletNetConfig::paper(0),
        TrackletNetConfig::paper(8),
        TrackletNetConfig::fast(0),
        TrackletNetConfig::fast(8),
    ] {
        let net = TrackletNet::new(&cfg, &dev, 7).unwrap();
        let batch = PairBatch::synthetic(3, cfg.appearance_rows, cfg.window, 1);
        let (f, m) = tensors(&batch, &dev);
        let out = net.forward(f, m);
        assert_eq!(out.dims(), [3, 2], "{cfg:?}");
        let v = out.into_data().try_to_vec::<f32>().unwrap();
        assert!(v.iter().all(|x| x.is_finite()), "{cfg:?}: {v:?}");
    }
    // The paper's FC1 width: 5 branches × 4 kernels × 8 × 128.
    assert_eq!(TrackletNetConfig::paper(512).fc_input(), 20480);
    assert_eq!(TrackletNetConfig::paper(0).fc_input(), 16384);
}

#[test]
fn parameter_count_matches_the_reference() {
    // Reference: ~1.12 M conv parameters per branch (section 1.4), FC layers by shape.
    let cfg = TrackletNetConfig::paper(512);
    let net = TrackletNet::new(&cfg, &cpu_device(), 0).unwrap();
    let conv_per_branch: usize = [(3usize, 16usize), (66, 64), (258, 128)]
        .iter()
        .map(|&(ci, co)| {
            [3usize, 5, 9, 13]
                .iter()
                .map(|k| ci * co * k + co)
                .sum::<usize>()
        })
        .sum();
    let fc = 20480 * 2048 + 2048 + 2048 * 1024 + 1024 + 1024 * 2 + 2;
    assert_eq!(net.param_count(), 5 * conv_per_branch + fc);
    assert!(
        (net.param_count() as f64 - 49.6e6).abs() < 0.1e6,
        "{}",
        net.param_count()
    );
}

#[test]
fn fused_and_separate_kernels_agree() {
    let dev = cpu_device();
    for cfg in [
        tiny(3, false, 3),
        tiny(3, true, 1),
        tiny(2, false, 2),
        TrackletNetConfig::fast(4),
    ] {
        let batch = PairBatch::synthetic(5, cfg.appearance_rows, cfg.window, 3);
        let a = TrackletNet::new(&cfg, &dev, 11)
            .unwrap()
            .with_fused_kernels(true);
        let b = TrackletNet::new(&cfg, &dev, 11)
            .unwrap()
            .with_fused_kernels(false);
        let (la, lb) = (logits(&a, &batch), logits(&b, &batch));
        assert!(
            max_diff(&la, &lb) < 1e-4 * (1.0 + la.iter().map(|x| x.abs()).fold(0.0, f32::max)),
            "{la:?} vs {lb:?}"
        );
    }
}

/// Rows are independent series: permuting appearance rows must not change the output, and the
/// location rows feed separate branches.
#[test]
fn appearance_rows_are_exchangeable() {
    let cfg = tiny(3, false, 3);
    let net = TrackletNet::new(&cfg, &cpu_device(), 5).unwrap();
    let batch = PairBatch::synthetic(2, 3, 16, 9);
    let mut swapped = batch.clone();
    let (rows, t) = (batch.rows, batch.t);
    for p in 0..batch.b {
        for f in 0..t {
            let a = p * rows * t + 4 * t + f;
            let c = p * rows * t + 6 * t + f;
            swapped.features.swap(a, c);
        }
    }
    assert!(max_diff(&logits(&net, &batch), &logits(&net, &swapped)) < 1e-5);
}

/// The gradient of one parameter tensor, flattened.
fn grad_of<const D: usize>(w: Tensor<D>, grads: &Gradients) -> Vec<f32> {
    w.grad(grads)
        .unwrap()
        .into_data()
        .try_to_vec::<f32>()
        .unwrap()
}

#[test]
fn gradients_match_finite_differences() {
    for fused in [false, true] {
        let cfg = tiny(2, false, 2);
        let batch = PairBatch::synthetic(6, 2, 16, 4);
        let labels = batch.labels.clone().unwrap();
        let ad = cpu_device().autodiff();
        let net = TrackletNet::new(&cfg, &ad, 3)
            .unwrap()
            .with_fused_kernels(fused);
        let (f, m) = tensors(&batch, &ad);
        let loss = cross_entropy(net.forward(f, m), &labels, &ad);
        let grads = loss.backward();
        let analytic: HashMap<&str, Vec<f32>> = [
            (
                "x.conv1.k3.weight",
                grad_of(net.location[0].conv1[1].weight.val(), &grads),
            ),
            (
                "h.conv2.k2.weight",
                grad_of(net.location[3].conv2[0].weight.val(), &grads),
            ),
            (
                "app.conv1.k2.weight",
                grad_of(net.appearance[0].conv1[0].weight.val(), &grads),
            ),
            (
                "app.conv3.k3.weight",
                grad_of(net.appearance[0].conv3[1].weight.val(), &grads),
            ),
            (
                "y.conv3.k2.bias",
                grad_of(net.location[1].conv3[0].bias.val(), &grads),
            ),
            ("fc2.bias", grad_of(net.fc[1].bias.val(), &grads)),
            ("fc1.weight", grad_of(net.fc[0].weight.val(), &grads)),
        ]
        .into_iter()
        .collect();

        // Finite differences on a plain device, perturbing stored values.
        let base: HashMap<String, (Vec<usize>, Vec<f32>)> = net
            .named_tensors()
            .into_iter()
            .map(|(n, s, v)| (n, (s, v)))
            .collect();
        let dev = cpu_device();
        let loss_of = |tensors: &HashMap<String, (Vec<usize>, Vec<f32>)>| -> f64 {
            let n = TrackletNet::from_tensors(&cfg, &dev, tensors)
                .unwrap()
                .with_fused_kernels(fused);
            let (f, m) = tensors_of(&batch, &dev);
            cross_entropy(n.forward(f, m), &labels, &dev)
                .into_data()
                .try_to_vec::<f32>()
                .unwrap()[0] as f64
        };
        let mut checked = 0;
        for (name, g) in &analytic {
            for idx in [0, g.len() / 2, g.len() - 1] {
                let eps = 1e-2f32;
                let mut plus = base.clone();
                plus.get_mut(*name).unwrap().1[idx] += eps;
                let mut minus = base.clone();
                minus.get_mut(*name).unwrap().1[idx] -= eps;
                let fd = (loss_of(&plus) - loss_of(&minus)) / (2.0 * eps as f64);
                let ad = g[idx] as f64;
                assert!(
                    (fd - ad).abs() <= 2e-3 + 0.05 * ad.abs().max(fd.abs()),
                    "fused={fused} {name}[{idx}]: finite difference {fd:.6} vs autodiff {ad:.6}"
                );
                checked += 1;
            }
        }
        assert_eq!(checked, 21);
    }
}

fn tensors_of(batch: &PairBatch, device: &Device) -> (Tensor<3>, Tensor<3>) {
    tensors(batch, device)
}

#[test]
fn save_load_round_trip_is_exact() {
    let dir = tempfile::tempdir().unwrap();
    let relative = TrackletNetConfig {
        relative_rows: true,
        link_prior: 0.75,
        ..TrackletNetConfig::fast(0)
    };
    for cfg in [tiny(3, true, 1), TrackletNetConfig::fast(2), relative] {
        let net = TrackletNet::new(&cfg, &cpu_device(), 21).unwrap();
        let path = dir.path().join("m.safetensors");
        net.save(&path).unwrap();
        let (cfg2, net2) = load(&path).unwrap();
        assert_eq!(cfg2, cfg);
        let batch = PairBatch::synthetic(4, cfg.appearance_rows, cfg.window, 8);
        assert_eq!(logits(&net, &batch), logits(&net2, &batch));
        let scorer = Scorer::load(&path).unwrap();
        assert_eq!(scorer.config(), &cfg);
        // No temp file left behind.
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");
    }
}

#[test]
fn the_appearance_projection_travels_with_the_model() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = tiny(2, true, 1).with_projection(3);
    let mut net = TrackletNet::new(&cfg, &cpu_device(), 5).unwrap();
    // The placeholder before a fit: the first rows of the identity, no centring.
    let p0 = net.projection().unwrap().clone();
    assert_eq!(p0.basis, vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
    let fitted = Projection::new(
        3,
        2,
        vec![0.5, 0.0, 0.0],
        vec![1.0, 2.0, 0.0, 0.0, 1.0, -1.0],
    )
    .unwrap();
    net.set_projection(fitted.clone()).unwrap();
    assert!(net
        .set_projection(Projection::new(4, 2, vec![0.0; 4], vec![0.0; 8]).unwrap())
        .is_err());
    let path = dir.path().join("p.safetensors");
    net.save(&path).unwrap();
    let (cfg2, net2) = load(&path).unwrap();
    assert_eq!(cfg2.appearance_input, 3);
    assert_eq!(net2.projection(), Some(&fitted));
    let mut out = [0.0f32; 2];
    fitted.project(&[1.5, 1.0, 1.0], &mut out);
    assert_eq!(out, [3.0, 0.0]);
    // A location-only config keeps its old JSON (no appearance_input key), so old files and
    // re-trained files stay byte-identical.
    let json = serde_json::to_string(&TrackletNetConfig::fast(0)).unwrap();
    assert!(!json.contains("appearance_input"), "{json}");
    // Weights without the projection: the error names the missing tensor.
    let map: HashMap<String, (Vec<usize>, Vec<f32>)> = net2
        .named_tensors()
        .into_iter()
        .filter(|(n, _, _)| n != BASIS_TENSOR)
        .map(|(n, s, v)| (n, (s, v)))
        .collect();
    match TrackletNet::from_tensors(&cfg, &cpu_device(), &map) {
        Err(NnError::MissingTensor(n)) => assert_eq!(n, BASIS_TENSOR),
        other => panic!("expected a missing-tensor error, got {other:?}"),
    }
}

#[test]
fn mismatched_files_give_typed_errors() {
    let dir = tempfile::tempdir().unwrap();
    let small = tiny(0, true, 3);
    let mut wide = small.clone();
    wide.channels = [3, 6, 2];
    let net = TrackletNet::new(&small, &cpu_device(), 1).unwrap();
    // The file's tensors are `small`'s, its metadata claims `wide`.
    let bytes = net.to_bytes().unwrap();
    let st = safetensors::SafeTensors::deserialize(&bytes).unwrap();
    let views: Vec<(String, safetensors::tensor::TensorView)> = st.tensors().into_iter().collect();
    let meta = HashMap::from([
        (
            CONFIG_KEY.to_string(),
            serde_json::to_string(&wide).unwrap(),
        ),
        (FORMAT_KEY.to_string(), FORMAT.to_string()),
    ]);
    let path = dir.path().join("bad.safetensors");
    std::fs::write(
        &path,
        safetensors::serialize(views.clone(), Some(meta)).unwrap(),
    )
    .unwrap();
    match load(&path) {
        Err(NnError::ShapeMismatch {
            tensor,
            expected,
            found,
        }) => {
            assert_eq!(tensor, "loc.conv2.k2.weight");
            assert_eq!(expected, vec![6, 8, 2]);
            assert_eq!(found, vec![4, 8, 2]);
            let msg = NnError::ShapeMismatch {
                tensor,
                expected,
                found,
            }
            .to_string();
            assert!(
                msg.contains("loc.conv2.k2.weight")
                    && msg.contains("[6, 8, 2]")
                    && msg.contains("[4, 8, 2]"),
                "{msg}"
            );
        }
        other => panic!("expected a shape mismatch, got {other:?}"),
    }
    // A setting this build does not know (a newer file): refused, naming it.
    let mut future = serde_json::to_value(&small).unwrap();
    future["warp_rows"] = true.into();
    let meta = HashMap::from([
        (CONFIG_KEY.to_string(), future.to_string()),
        (FORMAT_KEY.to_string(), FORMAT.to_string()),
    ]);
    std::fs::write(
        &path,
        safetensors::serialize(views.clone(), Some(meta)).unwrap(),
    )
    .unwrap();
    assert!(
        matches!(load(&path), Err(NnError::Config(m)) if m.contains("warp_rows")),
        "an unknown setting must be refused"
    );
    // No metadata at all.
    std::fs::write(&path, safetensors::serialize(views.clone(), None).unwrap()).unwrap();
    assert!(matches!(load(&path), Err(NnError::Format(_))));
    // A missing tensor.
    let fewer: Vec<_> = views
        .iter()
        .filter(|(n, _)| n != "fc1.bias")
        .cloned()
        .collect();
    let meta = HashMap::from([
        (
            CONFIG_KEY.to_string(),
            serde_json::to_string(&small).unwrap(),
        ),
        (FORMAT_KEY.to_string(), FORMAT.to_string()),
    ]);
    std::fs::write(
        &path,
        safetensors::serialize(fewer, Some(meta.clone())).unwrap(),
    )
    .unwrap();
    assert!(matches!(load(&path), Err(NnError::MissingTensor(n)) if n == "fc1.bias"));
    // An extra tensor.
    let extra_data = vec![0u8; 4];
    let mut more = views.clone();
    more.push((
        "stray".into(),
        safetensors::tensor::TensorView::new(safetensors::Dtype::F32, vec![1], &extra_data)
            .unwrap(),
    ));
    std::fs::write(
        &path,
        safetensors::serialize(more, Some(meta.clone())).unwrap(),
    )
    .unwrap();
    assert!(matches!(load(&path), Err(NnError::UnexpectedTensor(n)) if n == "stray"));
    // A NaN weight (a diverged training run): refused, naming the tensor and where.
    let bias = st.tensor("fc1.bias").unwrap();
    let mut poisoned = bias.data().to_vec();
    poisoned[4..8].copy_from_slice(&f32::NAN.to_le_bytes());
    let mut nan = views.clone();
    let at = nan.iter().position(|(n, _)| n == "fc1.bias").unwrap();
    nan[at].1 = safetensors::tensor::TensorView::new(
        safetensors::Dtype::F32,
        bias.shape().to_vec(),
        &poisoned,
    )
    .unwrap();
    std::fs::write(&path, safetensors::serialize(nan, Some(meta)).unwrap()).unwrap();
    match load(&path) {
        Err(e @ NnError::NonFinite { .. }) => {
            let msg = e.to_string();
            assert!(
                msg.contains("`fc1.bias`") && msg.contains("NaN at index 1"),
                "{msg}"
            );
        }
        other => panic!("expected a non-finite-weight error, got {other:?}"),
    }
    // Not a file at all.
    assert!(matches!(
        load(dir.path().join("absent")),
        Err(NnError::Io { .. })
    ));
}

#[test]
fn scorer_chunks_and_costs_are_consistent() {
    let cfg = tiny(2, false, 3);
    let net = TrackletNet::new(&cfg, &cpu_device(), 2).unwrap();
    let batch = PairBatch::synthetic(10, 2, 16, 6);
    let whole = logits(&net, &batch);
    let scorer = Scorer::new(net, cpu_device()).with_batch_size(3);
    let s = scorer.score(&batch).unwrap();
    let chunked = scorer.logits(&batch).unwrap();
    for (i, l) in chunked.iter().enumerate() {
        assert!((l[0] - whole[2 * i]).abs() < 1e-5 && (l[1] - whole[2 * i + 1]).abs() < 1e-5);
        let p = (l[0].exp()) / (l[0].exp() + l[1].exp());
        assert!((s.prob[i] - p).abs() < 1e-6);
        assert!((s.cost[i] - (l[1] - l[0])).abs() < 1e-6);
        assert!((s.cost[i] - ((1.0 - p) / p).ln()).abs() < 1e-3);
    }
    // Wrong row count is an error, not a panic.
    let bad = PairBatch::synthetic(2, 3, 16, 6);
    assert!(matches!(scorer.score(&bad), Err(NnError::Batch(_))));
    let mut broken = batch.clone();
    broken.masks.pop();
    assert!(matches!(scorer.score(&broken), Err(NnError::Batch(_))));
}

/// Trains until the validation accuracy exceeds `target` (checked every 50 steps) or `max_steps`.
fn train_until(
    trainer: &mut Trainer,
    val: &PairBatch,
    d: usize,
    batch: usize,
    max_steps: u64,
    target: f32,
    blank_location: bool,
) -> (u64, f32) {
    let mut acc = 0.0;
    for step in 0..max_steps {
        let mut b = PairBatch::synthetic(batch, d, 64, 17 + step);
        if blank_location {
            blank(&mut b);
        }
        let (loss, a) = trainer.step(&b);
        assert!(
            loss.is_finite() && (0.0..=1.0).contains(&a),
            "step {step}: loss {loss} acc {a}"
        );
        if (step + 1) % 50 == 0 {
            acc = trainer.evaluate(val).1;
            if acc > target {
                return (step + 1, acc);
            }
        }
    }
    (max_steps, acc)
}

fn blank(b: &mut PairBatch) {
    for p in 0..b.b {
        for v in &mut b.features[p * b.rows * b.t..(p * b.rows + 4) * b.t] {
            *v = 0.0;
        }
    }
}

#[test]
fn training_learns_a_separable_task_deterministically() {
    let cfg = TrackletNetConfig::fast(0);
    let tc = TrainConfig {
        lr: 3e-3,
        decay_steps: 0,
        seed: 3,
        ..TrainConfig::default()
    };
    let val = PairBatch::synthetic(256, 0, 64, 1_000_000);
    let mut trainer = Trainer::new(&cfg, tc.clone()).unwrap();
    let (_, acc0, _) = trainer.evaluate(&val);
    // Location-only evidence; the fast net leaves its plateau after a few hundred steps.
    let (steps, _) = train_until(&mut trainer, &val, 0, 64, 1500, 0.9, false);
    let (loss, acc, probs) = trainer.evaluate(&val);
    let auc = roc_auc(&probs, val.labels.as_deref().unwrap());
    eprintln!("fast(0): val accuracy {acc0:.3} -> {acc:.3} after {steps} steps, loss {loss:.3}, AUC {auc:.4}");
    assert!(acc > 0.9, "accuracy {acc} after {steps} steps");
    assert!(auc > 0.95, "auc {auc}");
    assert_eq!(trainer.steps() as u64, steps);

    // Same seed, same batches: bit-identical losses.
    let losses = |tc: &TrainConfig| -> Vec<f32> {
        let mut t = Trainer::new(&cfg, tc.clone()).unwrap();
        (0..4u64)
            .map(|s| t.step(&PairBatch::synthetic(32, 0, 64, s)).0)
            .collect()
    };
    assert_eq!(losses(&tc), losses(&tc));

    // The trained model survives a save/load into a Scorer.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("trained.safetensors");
    trainer.save(&path).unwrap();
    let scorer = Scorer::load(&path).unwrap();
    let s = scorer.score(&val).unwrap();
    for (a, b) in s.prob.iter().zip(&probs) {
        assert!((a - b).abs() < 1e-5);
    }
}

#[test]
fn training_with_appearance_rows() {
    // Appearance-only evidence: location rows are blanked, so the net must use the embeddings.
    let cfg = TrackletNetConfig::fast(4);
    let tc = TrainConfig {
        lr: 3e-3,
        decay_steps: 0,
        seed: 7,
        ..TrainConfig::default()
    };
    let mut val = PairBatch::synthetic(256, 4, 64, 99_999);
    blank(&mut val);
    let mut trainer = Trainer::new(&cfg, tc).unwrap();
    let (steps, acc) = train_until(&mut trainer, &val, 4, 32, 800, 0.9, true);
    eprintln!("fast(4), appearance only: val accuracy {acc:.3} after {steps} steps");
    assert!(acc > 0.9, "accuracy {acc} after {steps} steps");
}

#[test]
fn lr_schedule_decays_by_ten() {
    let tc = TrainConfig {
        lr: 1e-2,
        decay_steps: 2,
        lr_floor: 1e-4,
        ..TrainConfig::default()
    };
    let mut trainer = Trainer::new(&tiny(0, true, 3), tc).unwrap();
    let mut lrs = Vec::new();
    for s in 0..7u64 {
        lrs.push(trainer.lr());
        trainer.step(&PairBatch::synthetic(4, 0, 16, s));
    }
    let want = [1e-2, 1e-2, 1e-3, 1e-3, 1e-4, 1e-4, 1e-4];
    for (a, b) in lrs.iter().zip(want) {
        assert!((a - b).abs() < 1e-12, "{lrs:?}");
    }
    // Training needs labels.
    let mut unlabeled = PairBatch::synthetic(4, 0, 16, 0);
    unlabeled.labels = None;
    assert!(matches!(
        trainer.try_step(&unlabeled),
        Err(NnError::Batch(_))
    ));
}

#[test]
fn roc_auc_and_schedule() {
    // Label 0 (same) is the positive class; higher score = more likely the same.
    assert_eq!(roc_auc(&[0.9, 0.8, 0.3, 0.1], &[0, 0, 1, 1]), 1.0);
    assert_eq!(roc_auc(&[0.1, 0.2, 0.8, 0.9], &[0, 0, 1, 1]), 0.0);
    assert_eq!(roc_auc(&[0.5, 0.5, 0.5, 0.5], &[0, 1, 0, 1]), 0.5);
    assert!((roc_auc(&[0.9, 0.4, 0.6, 0.1], &[0, 0, 1, 1]) - 0.75).abs() < 1e-12);
    assert!(roc_auc(&[0.1, 0.2], &[1, 1]).is_nan());
    let tc = TrainConfig::default();
    assert_eq!(tc.lr_at(0), 1e-3);
    assert!((tc.lr_at(1999) - 1e-3).abs() < 1e-15);
    assert!((tc.lr_at(2000) - 1e-4).abs() < 1e-15);
    assert!((tc.lr_at(4000) - 1e-5).abs() < 1e-15);
    assert!((tc.lr_at(100_000) - 1e-5).abs() < 1e-15);
}

#[test]
fn config_validation_and_json() {
    let mut c = TrackletNetConfig::paper(16);
    c.validate().unwrap();
    let json = serde_json::to_string(&c).unwrap();
    assert_eq!(serde_json::from_str::<TrackletNetConfig>(&json).unwrap(), c);
    c.window = 60;
    assert!(matches!(c.validate(), Err(NnError::Config(_))));
    let mut c = TrackletNetConfig::fast(0);
    c.kernels = vec![3, 3];
    assert!(c.validate().is_err());
    assert!(TrackletNet::new(&c, &cpu_device(), 0).is_err());
}

#[test]
fn public_types_are_thread_safe() {
    fn send_sync<T: Send + Sync>() {}
    send_sync::<TrackletNet>();
    send_sync::<Scorer>();
    send_sync::<PairBatch>();
    send_sync::<NnError>();
    fn send<T: Send>() {}
    send::<Trainer>();
}

#[test]
fn training_resumes_from_a_loaded_model() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.safetensors");
    let cfg = tiny(2, false, 3);
    TrackletNet::new(&cfg, &cpu_device(), 4)
        .unwrap()
        .save(&path)
        .unwrap();
    let (_, net) = load(&path).unwrap();
    let before = net.named_tensors();
    let mut trainer = Trainer::from_model(net, TrainConfig::default(), cpu_device());
    let batch = PairBatch::synthetic(8, 2, 16, 1);
    let (l1, _) = trainer.step(&batch);
    let (l2, _) = trainer.step(&batch);
    assert!(l1.is_finite() && l2.is_finite() && l1 != l2);
    let after = trainer.model().named_tensors();
    assert!(before
        .iter()
        .zip(&after)
        .all(|(a, b)| a.0 == b.0 && a.1 == b.1));
    assert!(
        before.iter().zip(&after).any(|(a, b)| a.2 != b.2),
        "weights did not move"
    );
}
