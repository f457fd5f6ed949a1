//! Embedding a sequence's detections: decode each frame once, crop its detections, batch crops across
//! frames through the network, and cache the result on disk.

use std::path::Path;

use rayon::prelude::*;
use tnt_mot::{Detection, SeqDir};

use crate::cache;
use crate::crop::{crop_into, CROP_LEN};
use crate::error::{io_err, ReidError, Result};
use crate::net::ReidNet;
use crate::weights::{ReidWeights, DIM};

/// Crops per network batch by default (burn's network and the bf16 one; see [`AVX2_BATCH`]).
pub const DEFAULT_BATCH: usize = 32;
/// Crops per batch by default for the i16 and fp32 AVX2 networks: smaller batches keep their
/// activations in the cache, and on a 2-core AMD EPYC batches of 8 ran fastest (docs/appearance.md).
pub const AVX2_BATCH: usize = 8;

/// A native CPU network that runs in place of burn's.
#[cfg(target_arch = "x86_64")]
enum CpuNet {
    /// bf16 on AVX-512 BF16.
    Bf16(crate::fast::FastNet),
    /// i16 on AVX2 + FMA.
    I16(crate::fast16::I16Net),
    /// fp32 on AVX2 + FMA.
    Fp32(crate::fast32::Fp32Net),
}

#[cfg(target_arch = "x86_64")]
impl CpuNet {
    /// The backend's name, as [`Embedder::backend`] reports it.
    fn name(&self) -> &'static str {
        match self {
            CpuNet::Bf16(_) => "bf16-avx512",
            CpuNet::I16(_) => "i16-avx2",
            CpuNet::Fp32(_) => "fp32-avx2",
        }
    }

    /// The backend's default batch.
    fn batch(&self) -> usize {
        match self {
            CpuNet::Bf16(_) => DEFAULT_BATCH,
            CpuNet::I16(_) | CpuNet::Fp32(_) => AVX2_BATCH,
        }
    }

    /// Embeds `n` normalised crops: `n x 512`.
    fn embed(&self, crops: &[f32], n: usize) -> Vec<f32> {
        match self {
            CpuNet::Bf16(f) => f.embed(crops, n),
            CpuNet::I16(f) => f.embed(crops, n),
            CpuNet::Fp32(f) => f.embed(crops, n),
        }
    }
}

/// The re-ID network with its batch size and weight fingerprint. On the CPU it runs the bf16
/// [`crate::FastNet`] where the CPU has AVX-512 BF16, else the 16-bit integer [`crate::I16Net`] where
/// it has AVX2 and FMA, unless the fp32 [`crate::Fp32Net`] (`TNT_REID_BACKEND=fp32`) or the burn
/// network (`TNT_REID_BACKEND=burn`) is asked for.
pub struct Embedder {
    net: ReidNet,
    #[cfg(target_arch = "x86_64")]
    fast: Option<CpuNet>,
    /// Crops per forward pass.
    pub batch: usize,
    fingerprint: u64,
}

/// Whether a sequence has frame images (its first frame's image file exists).
pub fn has_images(seq: &SeqDir) -> bool {
    seq.image_path(1).is_file()
}

/// Decodes one frame image to RGB8: (width, height, pixels).
pub fn decode(path: &Path) -> Result<(u32, u32, Vec<u8>)> {
    let bytes = std::fs::read(path).map_err(io_err(path))?;
    let img = image::load_from_memory(&bytes).map_err(|e| ReidError::Image {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    // An RGB frame (every JPEG here) is taken as it is, without a copy.
    let rgb = img.into_rgb8();
    let (w, h) = rgb.dimensions();
    Ok((w, h, rgb.into_raw()))
}

impl Embedder {
    /// An embedder for `weights` on `device` (a native CPU network when available, unless
    /// `TNT_REID_BACKEND=burn`).
    pub fn new(weights: &ReidWeights, device: &burn::tensor::Device) -> Embedder {
        let burn_only = std::env::var("TNT_REID_BACKEND").is_ok_and(|v| v == "burn");
        Self::with_backend(weights, device, !burn_only)
    }

    /// An embedder that uses a native CPU network (bf16 on AVX-512 BF16, else i16 on AVX2 + FMA, or
    /// fp32 there with `TNT_REID_BACKEND=fp32`) if `fast`, `device` is the CPU and the CPU supports
    /// one, else burn on `device`.
    pub fn with_backend(
        weights: &ReidWeights,
        device: &burn::tensor::Device,
        fast: bool,
    ) -> Embedder {
        let fast = fast && *device == crate::cpu_device();
        // The native networks exist only on x86_64; elsewhere `fast` has nothing to pick.
        #[cfg(not(target_arch = "x86_64"))]
        let _ = fast;
        #[cfg(target_arch = "x86_64")]
        let fast_net = if fast {
            let fp32 = || crate::fast32::Fp32Net::new(weights).map(CpuNet::Fp32);
            if std::env::var("TNT_REID_BACKEND").is_ok_and(|v| v == "fp32") {
                fp32()
            } else {
                crate::fast::FastNet::new(weights)
                    .map(CpuNet::Bf16)
                    .or_else(|| crate::fast16::I16Net::new(weights).map(CpuNet::I16))
                    .or_else(fp32)
            }
        } else {
            None
        };
        #[cfg(target_arch = "x86_64")]
        let batch = fast_net.as_ref().map_or(DEFAULT_BATCH, CpuNet::batch);
        #[cfg(not(target_arch = "x86_64"))]
        let batch = DEFAULT_BATCH;
        Embedder {
            net: ReidNet::new(weights, device),
            #[cfg(target_arch = "x86_64")]
            fast: fast_net,
            batch,
            fingerprint: weights.fingerprint(),
        }
    }

    /// Which network runs: `"bf16-avx512"`, `"i16-avx2"`, `"fp32-avx2"` or `"burn"`.
    pub fn backend(&self) -> &'static str {
        #[cfg(target_arch = "x86_64")]
        if let Some(f) = &self.fast {
            return f.name();
        }
        "burn"
    }

    /// A fingerprint of the weights and the numerics (part of the cache key).
    fn key(&self) -> u64 {
        let numerics = match self.backend() {
            "burn" => 0,
            "bf16-avx512" => 1,
            "i16-avx2" => 4,
            // 2 was the fp32 network before its 3x3 convolutions became Winograd F(4x4, 3x3).
            _ => 5,
        };
        self.fingerprint ^ numerics
    }

    /// Embeds `crops.len() / CROP_LEN` normalised crops in batches: `n x 512`.
    pub fn embed_crops(&self, crops: &[f32]) -> Vec<f32> {
        let n = crops.len() / CROP_LEN;
        let mut out = Vec::with_capacity(n * DIM);
        for chunk in crops.chunks(self.batch.max(1) * CROP_LEN) {
            let k = chunk.len() / CROP_LEN;
            #[cfg(target_arch = "x86_64")]
            if let Some(f) = &self.fast {
                out.extend(f.embed(chunk, k));
                continue;
            }
            out.extend(self.net.embed(chunk, k));
        }
        out
    }

    /// Embeds every detection of `dets` (in order) from the sequence's frame images;
    /// `progress(k)` is called with the number of detections done so far.
    pub fn embed_detections(
        &self,
        seq: &SeqDir,
        dets: &[Detection],
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<Vec<f32>> {
        let mut out = vec![0.0f32; dets.len() * DIM];
        self.embed_into(seq, dets, &vec![true; dets.len()], &mut out, progress)?;
        Ok(out)
    }

    /// Embeds the detections `i` of `dets` with `which[i]` into rows `i` of `out` (`dets.len() x
    /// 512`), leaving the other rows as they are. On the native CPU networks a row's values do not
    /// depend on which other rows are embedded with it (each crop's sums run in the same order
    /// whatever the batch; tested), so a cache filled over several runs holds the same bits as one
    /// filled at once. `progress(k)` is called with the number of rows done so far.
    pub fn embed_into(
        &self,
        seq: &SeqDir,
        dets: &[Detection],
        which: &[bool],
        out: &mut [f32],
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<()> {
        assert_eq!(which.len(), dets.len(), "one flag per detection");
        assert_eq!(out.len(), dets.len() * DIM, "one row per detection");
        // Detection indices by frame, frames in order.
        let mut order: Vec<usize> = (0..dets.len()).filter(|&i| which[i]).collect();
        order.sort_by_key(|&i| (dets[i].frame, i));
        let mut frames: Vec<(u32, Vec<usize>)> = Vec::new();
        for i in order {
            match frames.last_mut() {
                Some((f, v)) if *f == dets[i].frame => v.push(i),
                _ => frames.push((dets[i].frame, vec![i])),
            }
        }
        // Groups of whole frames holding about one batch of crops each.
        let mut groups: Vec<std::ops::Range<usize>> = Vec::new();
        let mut k = 0;
        while k < frames.len() {
            let mut end = k;
            let mut n = 0;
            while end < frames.len() && (n < self.batch || end == k) {
                n += frames[end].1.len();
                end += 1;
            }
            groups.push(k..end);
            k = end;
        }
        // Decoding + cropping one group's frames (in parallel).
        let crops_of = |g: &std::ops::Range<usize>| -> Result<Vec<f32>> {
            let parts: Vec<Vec<f32>> = frames[g.clone()]
                .par_iter()
                .map(|(f, idx)| -> Result<Vec<f32>> {
                    let path = seq.image_path(*f);
                    let (w, h, rgb) = decode(&path)?;
                    // Boxes are in seqinfo.ini's pixels: a frame of another size would crop
                    // the wrong places.
                    if let Some(reason) = seq.info.frame_size_mismatch((w, h)) {
                        return Err(ReidError::FrameSize { path, reason });
                    }
                    let mut c = vec![0.0f32; idx.len() * CROP_LEN];
                    for (slot, &i) in c.chunks_exact_mut(CROP_LEN).zip(idx) {
                        let b = dets[i].bbox;
                        crop_into(&rgb, w, h, (b.x, b.y, b.w, b.h), slot);
                    }
                    Ok(c)
                })
                .collect::<Result<_>>()?;
            Ok(parts.concat())
        };
        let mut done = 0usize;
        // The next group is decoded while the network embeds the current one.
        let mut pending = groups.first().map(&crops_of).transpose()?;
        for (gi, g) in groups.iter().enumerate() {
            let flat = pending.take().unwrap_or_default();
            let (emb, next) = rayon::join(
                || self.embed_crops(&flat),
                || groups.get(gi + 1).map(&crops_of).transpose(),
            );
            pending = next?;
            let rows = frames[g.clone()]
                .iter()
                .flat_map(|(_, idx)| idx.iter().copied());
            for (r, i) in emb.chunks_exact(DIM).zip(rows) {
                out[i * DIM..(i + 1) * DIM].copy_from_slice(r);
            }
            done += flat.len() / CROP_LEN;
            progress(done);
        }
        Ok(())
    }

    /// The sequence's embeddings for detection file `det_path` (parsed as `dets`): every row when
    /// `needed` is `None`, else the rows `i` with `needed[i]` (zeros in the others). Rows the cache
    /// in `cache_dir` holds are read from it; the rest are computed, and the cache file is written
    /// back with them added. `progress(done, total)` counts the rows computed. Returns the
    /// embeddings and how many rows were computed (0: all from the cache).
    pub fn sequence_embeddings(
        &self,
        seq: &SeqDir,
        det_path: &Path,
        dets: &[Detection],
        needed: Option<&[bool]>,
        cache_dir: Option<&Path>,
        progress: &(dyn Fn(usize, usize) + Sync),
    ) -> Result<(Vec<f32>, usize)> {
        let want: Vec<bool> = match needed {
            Some(m) => {
                assert_eq!(m.len(), dets.len(), "one flag per detection");
                m.to_vec()
            }
            None => vec![true; dets.len()],
        };
        let Some(dir) = cache_dir else {
            let total = want.iter().filter(|&&w| w).count();
            let mut v = vec![0.0f32; dets.len() * DIM];
            self.embed_into(seq, dets, &want, &mut v, &|k| progress(k, total))?;
            return Ok((v, total));
        };
        let det_bytes = std::fs::read(det_path).map_err(io_err(det_path))?;
        let mut frames: Vec<u32> = dets.iter().map(|d| d.frame).collect();
        frames.sort_unstable();
        frames.dedup();
        let mut images = Vec::with_capacity(frames.len());
        for f in frames {
            let p = seq.image_path(f);
            let len = std::fs::metadata(&p).map_err(io_err(&p))?.len();
            images.push((
                p.file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default(),
                len,
            ));
        }
        let key = cache::cache_key(&det_bytes, &images, self.key());
        let stem = det_path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "det".into());
        let path = cache::cache_path(dir, seq.name(), &stem, key);
        let (mut data, mut held) = cache::read(&path, key, dets.len(), DIM)?
            .unwrap_or_else(|| (vec![0.0; dets.len() * DIM], vec![false; dets.len()]));
        let missing: Vec<bool> = want.iter().zip(&held).map(|(&w, &h)| w && !h).collect();
        let total = missing.iter().filter(|&&m| m).count();
        if total == 0 {
            return Ok((data, 0));
        }
        self.embed_into(seq, dets, &missing, &mut data, &|k| progress(k, total))?;
        held.iter_mut().zip(&missing).for_each(|(h, &m)| *h |= m);
        cache::write(&path, key, DIM, &data, &held)?;
        // Rows held but not asked for are returned too: they are real embeddings.
        Ok((data, total))
    }
}
