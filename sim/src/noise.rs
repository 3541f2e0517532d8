//! Coloured (Gaussian-filtered) noise for simulations (thesis §3.1.1,
//! eq. 3.1, listing B.1): white noise per channel convolved with a Gaussian
//! kernel of width `s`, truncated at `|t| ≤ 9s` ([`KERNEL_CUTOFF`]), so that
//! each channel keeps the variance `σ_i²` and has the autocorrelation
//! `exp(−τ²/(4s²))` that `activeinf_exact::covariance` assumes; the white
//! noise comes from a generator implemented here, so a seed gives
//! bit-identical noise on every platform. `docs/simulation.md` explains the
//! differences from listing B.1, the truncation error and the
//! reproducibility guarantees.
//!
//! ```
//! use activeinf_sim::noise::{sample_count, ColouredNoise};
//!
//! let noise = ColouredNoise { sigma: vec![0.1, 0.02], smoothness: 0.01, seed: 7 };
//! let dt = 1e-3;
//! let w = noise.generate(dt, sample_count(2.0, dt)?)?;
//! assert_eq!((w.channels(), w.len()), (2, 2001));
//! let first = w.sample(0); // one value per channel at t = 0
//! assert_eq!(first.len(), 2);
//! let second_channel: Vec<f64> = w.channel(1).collect();
//! assert_eq!(second_channel.len(), 2001);
//! # Ok::<(), activeinf_sim::noise::NoiseError>(())
//! ```

use core::fmt;
use std::sync::{Arc, Mutex};
use std::vec::Vec;

use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlannerScalar};

/// The kernel keeps the taps with `|t| ≤ KERNEL_CUTOFF · s`.
///
/// The variance this discards is at most `2·e⁻⁸¹ ≈ 1.3·10⁻³⁵` of the total
/// for any `dt`, and `erfc(9) ≈ 4.1·10⁻³⁷` when `dt ≪ s`; the end taps are
/// below the f64 resolution of the peak tap, so high-order finite
/// differences of the noise see no step at the cut (see the
/// [module documentation](crate::noise)).
pub const KERNEL_CUTOFF: f64 = 9.0;

/// A specification of coloured noise: one white-noise standard deviation per
/// channel, a common kernel width and a seed.
#[derive(Debug, Clone, PartialEq)]
pub struct ColouredNoise {
    /// Standard deviation `σ_i` of channel `i` (the listing's `sigma`); each
    /// must be positive and finite. Its length is the number of channels.
    pub sigma: Vec<f64>,
    /// Kernel width `s` in seconds (the listing's `s`), positive and finite.
    /// Larger is smoother: the autocorrelation is `exp(−τ²/(4s²))`.
    pub smoothness: f64,
    /// Seed of the white noise; equal seeds give bit-identical signals.
    pub seed: u64,
}

impl ColouredNoise {
    /// Generates `samples` samples of every channel at times `0, dt, 2dt, …`.
    ///
    /// For a run of `T` seconds pass [`sample_count(T, dt)`](sample_count),
    /// `round(T/dt) + 1`. Zero samples give an empty signal.
    ///
    /// # Errors
    ///
    /// [`NoiseError`] when `sigma` is empty, a `σ_i`, `s` or `dt` is not
    /// positive and finite, or the signal or kernel would not fit in memory.
    ///
    /// ```
    /// use activeinf_sim::noise::ColouredNoise;
    ///
    /// let noise = ColouredNoise { sigma: vec![1.0], smoothness: 0.05, seed: 1 };
    /// let a = noise.generate(0.01, 500)?;
    /// let b = noise.generate(0.01, 500)?;
    /// assert_eq!(a, b);
    /// # Ok::<(), activeinf_sim::noise::NoiseError>(())
    /// ```
    pub fn generate(&self, dt: f64, samples: usize) -> Result<NoiseSignal, NoiseError> {
        let taps = self.checked_kernel(dt)?;
        let channels = self.sigma.len();
        let too_large = NoiseError::TooLarge { channels, samples, taps: taps.len() };
        let total = samples.checked_mul(channels).ok_or(too_large.clone())?;
        let mut data = zeroed(total).ok_or(too_large.clone())?;
        if samples == 0 {
            return Ok(NoiseSignal { channels, samples, data });
        }
        let mut convolver = FftConvolver::new(&taps, samples).ok_or(too_large)?;
        let mut stream = Xoshiro256StarStar::from_seed(self.seed);
        for (channel, &sigma) in self.sigma.iter().enumerate() {
            let mut gaussian = Gaussian::new(stream.clone());
            for value in convolver.white.iter_mut() {
                *value = gaussian.next();
            }
            let filtered = convolver.correlate();
            for (k, &sum) in filtered.iter().enumerate() {
                data[k * channels + channel] = sigma * sum;
            }
            stream.jump();
        }
        Ok(NoiseSignal { channels, samples, data })
    }

    /// The same signal as [`generate`](Self::generate) by the direct sum of
    /// eq. 3.1: `O(samples · taps)` operations instead of
    /// `O(samples · log taps)`, in a fixed summation order built from
    /// additions and multiplications only, so that a seed gives the same bits on
    /// every platform whatever its `sin` and `cos`. The two differ by the
    /// rounding of the FFT, which [`fft_error_bound`] bounds.
    ///
    /// # Errors
    ///
    /// As [`generate`](Self::generate).
    ///
    /// ```
    /// use activeinf_sim::noise::ColouredNoise;
    ///
    /// let noise = ColouredNoise { sigma: vec![1.0], smoothness: 0.05, seed: 1 };
    /// let (fast, direct) = (noise.generate(0.01, 500)?, noise.generate_direct(0.01, 500)?);
    /// let worst = fast.as_slice().iter().zip(direct.as_slice()).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    /// assert!(worst < 1e-12);
    /// # Ok::<(), activeinf_sim::noise::NoiseError>(())
    /// ```
    pub fn generate_direct(&self, dt: f64, samples: usize) -> Result<NoiseSignal, NoiseError> {
        let taps = self.checked_kernel(dt)?;
        let channels = self.sigma.len();
        let too_large = NoiseError::TooLarge { channels, samples, taps: taps.len() };
        let white_len = samples.checked_add(taps.len() - 1).ok_or(too_large.clone())?;
        let total = samples.checked_mul(channels).ok_or(too_large.clone())?;
        let mut data = zeroed(total).ok_or(too_large.clone())?;
        let mut white = zeroed(white_len).ok_or(too_large)?;

        let mut stream = Xoshiro256StarStar::from_seed(self.seed);
        for (channel, &sigma) in self.sigma.iter().enumerate() {
            let mut gaussian = Gaussian::new(stream.clone());
            for value in white.iter_mut() {
                *value = gaussian.next();
            }
            // White sample m lies at time (m − K)·dt, so window k is centred
            // on t = k·dt; the taps are symmetric, so this correlation is the
            // convolution of eq. 3.1. The explicit loop fixes the summation
            // order, which keeps the result bit-reproducible.
            for (k, window) in white.windows(taps.len()).enumerate() {
                let mut sum = 0.0;
                for (&x, &h) in window.iter().zip(&taps) {
                    sum += x * h;
                }
                data[k * channels + channel] = sigma * sum;
            }
            stream.jump();
        }
        Ok(NoiseSignal { channels, samples, data })
    }

    /// The kernel, after checking `sigma`.
    fn checked_kernel(&self, dt: f64) -> Result<Vec<f64>, NoiseError> {
        if self.sigma.is_empty() {
            return Err(NoiseError::NoChannels);
        }
        for (channel, &value) in self.sigma.iter().enumerate() {
            if !(value.is_finite() && value > 0.0) {
                return Err(NoiseError::Sigma { channel, value });
            }
        }
        gaussian_kernel(self.smoothness, dt)
    }
}

/// The FFT length for a kernel of `taps` taps: the power of two at least
/// four times as long (so that at least three quarters of each transform is
/// new output), and at least 64. It depends on the kernel only, never on the
/// run length, which keeps a longer run an extension of a shorter one.
/// `None` if it overflows.
pub fn fft_len(taps: usize) -> Option<usize> {
    taps.checked_mul(4)?.checked_next_power_of_two().map(|n| n.max(64))
}

/// An upper bound on `max_k |generate_k − generate_direct_k|` for one
/// channel of standard deviation `sigma`: `taps` kernel taps of 2-norm
/// `kernel_norm` (1 up to the truncation, see [`gaussian_kernel`]), the
/// largest 2-norm `white_norm` of the unit white noise that one transform
/// reads (two segments of `fft_len(taps) − taps + 1` samples) and the
/// largest `Σ_j |w_{k+j} h_j|` of the direct sum, `direct_magnitude`.
///
/// Each transform of length `N = 2^L` is computed by L stages of butterflies
/// whose every output has relative error at most `η = μ + γ₄(√2 + μ)`
/// (Higham, *Accuracy and Stability of Numerical Algorithms*, §24.1), with
/// `μ ≤ 16u` the error of a twiddle factor computed from a rounded angle
/// (`u = 2⁻⁵³`), so a transform's error in 2-norm is at most
/// `δ‖X‖₂`, `δ = Lη/(1 − Lη)`. The convolution is `y = W⁻¹(Wx ⊙ Wh)/N`; with
/// `‖Wx‖₂ = √N‖x‖₂`, `‖Wh‖_∞ ≤ ‖h‖₁ ≤ √N‖h‖₂` and one rounding per complex
/// product (`√2·γ₂`) its error in 2-norm, and so at any one sample, is
/// at most `(3δ + √2·γ₂ + 3δ²)·√N·‖x‖₂‖h‖₂`. A sample sums the
/// outputs of at most two transforms, the direct sum of `taps` products
/// errs by at most `γ_taps·Σ|w h|`, and both are multiplied by σ, which
/// rounds once more. The bound is loose by orders of magnitude (it adds
/// worst cases that do not occur together); it is meant to show that the
/// two methods agree to far below the noise's own size, not how closely.
pub fn fft_error_bound(sigma: f64, taps: usize, kernel_norm: f64, white_norm: f64, direct_magnitude: f64) -> f64 {
    let u = f64::EPSILON / 2.0;
    let gamma = |k: f64| k * u / (1.0 - k * u);
    let n = fft_len(taps).unwrap_or(usize::MAX) as f64;
    let stages = n.log2();
    let mu = 16.0 * u;
    let eta = mu + gamma(4.0) * (core::f64::consts::SQRT_2 + mu);
    let delta = stages * eta / (1.0 - stages * eta);
    let per_transform = (3.0 * delta + core::f64::consts::SQRT_2 * gamma(2.0) + 3.0 * delta * delta)
        * n.sqrt()
        * white_norm
        * kernel_norm;
    let fft = 2.0 * per_transform;
    let direct = gamma(taps as f64) * direct_magnitude;
    let largest = direct_magnitude + fft + direct;
    sigma * (fft + direct) * (1.0 + u) + 2.0 * u * sigma * largest
}

/// The forward transform of one length and a kernel's spectrum in it,
/// scaled by `1/N` (exact: N is a power of two).
struct KernelTransform {
    taps: Vec<f64>,
    fft: Arc<dyn Fft<f64>>,
    spectrum: Vec<Complex<f64>>,
}

/// The last kernel transformed, shared by every later signal with the same
/// taps (a run's process and observation noise often have one kernel):
/// planning a transform (its twiddle factors) costs more than using it.
static LAST_KERNEL: Mutex<Option<Arc<KernelTransform>>> = Mutex::new(None);

impl KernelTransform {
    /// The transform of `taps`, from [`LAST_KERNEL`] when it holds the same
    /// taps. `None` if the buffers do not fit in memory.
    fn of(taps: &[f64]) -> Option<Arc<KernelTransform>> {
        // The cache only ever holds a finished transform, so one left by a
        // panicking thread is still whole.
        let mut last = LAST_KERNEL.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        if let Some(kernel) = last.as_ref().filter(|k| k.taps == taps) {
            return Some(Arc::clone(kernel));
        }
        let n = fft_len(taps.len())?;
        // The scalar planner: the SIMD ones may order operations
        // differently on different processors.
        let fft = FftPlannerScalar::new().plan_fft_forward(n);
        let mut spectrum = complex_zeros(n)?;
        for (s, &h) in spectrum.iter_mut().zip(taps) {
            s.re = h;
        }
        let mut scratch = complex_zeros(fft.get_inplace_scratch_len())?;
        fft.process_with_scratch(&mut spectrum, &mut scratch);
        let scale = 1.0 / n as f64;
        spectrum.iter_mut().for_each(|s| *s = s.scale(scale));
        let kernel = Arc::new(KernelTransform { taps: taps.to_vec(), fft, spectrum });
        *last = Some(Arc::clone(&kernel));
        Some(kernel)
    }
}

fn complex_zeros(len: usize) -> Option<Vec<Complex<f64>>> {
    let mut v = Vec::new();
    v.try_reserve_exact(len).ok()?;
    v.resize(len, Complex::new(0.0, 0.0));
    Some(v)
}

/// Correlation of white noise with a symmetric kernel by overlap-add FFTs
/// of one fixed length: two segments of real white noise ride in one
/// complex transform (the kernel is real, so the real and imaginary parts
/// of the result are the two segments' convolutions).
struct FftConvolver {
    /// The unit white noise the caller fills: whole pairs of segments, at
    /// least `samples + taps − 1` long (the tail beyond that is drawn from
    /// the same stream, so a shorter run reads a prefix of a longer one's).
    white: Vec<f64>,
    kernel: Arc<KernelTransform>,
    buffer: Vec<Complex<f64>>,
    scratch: Vec<Complex<f64>>,
    accumulator: Vec<f64>,
    segment: usize,
    samples: usize,
}

impl FftConvolver {
    /// `None` if the buffers do not fit in memory.
    fn new(taps: &[f64], samples: usize) -> Option<Self> {
        let kernel = KernelTransform::of(taps)?;
        let n = kernel.spectrum.len();
        let segment = n - taps.len() + 1;
        let white_len = samples.checked_add(taps.len() - 1)?;
        let pairs = white_len.div_ceil(2 * segment);
        let white = zeroed(pairs.checked_mul(2 * segment)?)?;
        let accumulator = zeroed(white.len().checked_add(n)?)?;
        let scratch = complex_zeros(kernel.fft.get_inplace_scratch_len())?;
        let buffer = complex_zeros(n)?;
        Some(FftConvolver { white, kernel, buffer, scratch, accumulator, segment, samples })
    }

    /// `Σ_j white[k + j]·h_j` for `k = 0 … samples − 1`. The segments are
    /// added in order, so every sample's sum has the same terms in the same
    /// order whatever the run length.
    fn correlate(&mut self) -> &[f64] {
        let (l, n) = (self.segment, self.buffer.len());
        self.accumulator.iter_mut().for_each(|a| *a = 0.0);
        for (pair, white) in self.white.chunks_exact(2 * l).enumerate() {
            let (first, second) = white.split_at(l);
            for (b, (&re, &im)) in self.buffer.iter_mut().zip(first.iter().zip(second)) {
                *b = Complex::new(re, im);
            }
            self.buffer[l..].iter_mut().for_each(|b| *b = Complex::new(0.0, 0.0));
            self.kernel.fft.process_with_scratch(&mut self.buffer, &mut self.scratch);
            // The inverse transform as conj(F(conj(X·H))): conjugation is
            // exact, and one plan serves both directions.
            for (b, s) in self.buffer.iter_mut().zip(&self.kernel.spectrum) {
                *b = (*b * s).conj();
            }
            self.kernel.fft.process_with_scratch(&mut self.buffer, &mut self.scratch);
            let start = 2 * pair * l;
            for (a, b) in self.accumulator[start..start + n].iter_mut().zip(&self.buffer) {
                *a += b.re;
            }
            // Imaginary parts of the conjugate: negated.
            for (a, b) in self.accumulator[start + l..start + l + n].iter_mut().zip(&self.buffer) {
                *a -= b.im;
            }
        }
        // Full-convolution index k + taps − 1 is window k of the correlation
        // (the taps are symmetric).
        let taps = self.kernel.taps.len();
        &self.accumulator[taps - 1..taps - 1 + self.samples]
    }
}

/// `round(duration / dt) + 1`: the number of samples at `0, dt, …, T` in a
/// run of `duration` seconds (the listing's `length(0:dt:T)`, rounded rather
/// than truncated so that e.g. `T = 0.3, dt = 0.1` gives 4).
///
/// # Errors
///
/// [`NoiseError::TimeStep`] when `dt` is not positive and finite,
/// [`NoiseError::Duration`] when `duration` is negative or not finite, and
/// [`NoiseError::TooLarge`] when the count does not fit in `usize`.
///
/// ```
/// assert_eq!(activeinf_sim::noise::sample_count(1.0, 1e-3), Ok(1001));
/// ```
pub fn sample_count(duration: f64, dt: f64) -> Result<usize, NoiseError> {
    check_dt(dt)?;
    if !(duration.is_finite() && duration >= 0.0) {
        return Err(NoiseError::Duration { value: duration });
    }
    let steps = (duration / dt).round();
    // 2⁵³ keeps the conversion exact and far beyond any storable signal.
    if steps >= 9_007_199_254_740_992.0 || steps >= usize::MAX as f64 {
        return Err(NoiseError::TooLarge { channels: 1, samples: usize::MAX, taps: 1 });
    }
    Ok(steps as usize + 1)
}

/// The taps `h(j·dt)` of eq. 3.1 for `j = −K, …, K`, where `K` is the largest
/// integer with `K·dt ≤ 9s` ([`KERNEL_CUTOFF`]; a relative slack of `10⁻¹²`
/// keeps the end taps when `9s/dt` is an integer spoilt by rounding).
///
/// `Σ h²` is the factor by which the noise variance differs from `σ²`.
///
/// # Errors
///
/// [`NoiseError::Smoothness`] or [`NoiseError::TimeStep`] when `s` or `dt`
/// is not positive and finite, [`NoiseError::TooLarge`] when `9s/dt` is too
/// large to store the kernel.
///
/// ```
/// let taps = activeinf_sim::noise::gaussian_kernel(0.01, 1e-3)?;
/// assert_eq!(taps.len(), 181);
/// let energy: f64 = taps.iter().map(|h| h * h).sum();
/// assert!((energy - 1.0).abs() < 1e-12);
/// # Ok::<(), activeinf_sim::noise::NoiseError>(())
/// ```
pub fn gaussian_kernel(smoothness: f64, dt: f64) -> Result<Vec<f64>, NoiseError> {
    if !(smoothness.is_finite() && smoothness > 0.0) {
        return Err(NoiseError::Smoothness { value: smoothness });
    }
    check_dt(dt)?;
    let reach = (KERNEL_CUTOFF * smoothness / dt * (1.0 + 1e-12)).floor();
    // Beyond 2³² taps per side the kernel alone needs 64 GiB.
    if reach >= 4_294_967_296.0 {
        return Err(NoiseError::TooLarge { channels: 1, samples: 1, taps: usize::MAX });
    }
    let half = reach as usize;
    let len = 2 * half + 1;
    let mut taps = zeroed(len).ok_or(NoiseError::TooLarge { channels: 1, samples: 1, taps: len })?;
    let scale = (dt / (smoothness * core::f64::consts::PI.sqrt())).sqrt();
    for j in 0..=half {
        let h = scale * tap_exponential(j, dt, smoothness);
        taps[half + j] = h;
        taps[half - j] = h;
    }
    Ok(taps)
}

/// `exp(−(j·dt)² / (2s²))`, the shape of the kernel.
fn tap_exponential(j: usize, dt: f64, smoothness: f64) -> f64 {
    let t = j as f64 * dt;
    exp(-(t * t) / (2.0 * smoothness * smoothness))
}

fn check_dt(dt: f64) -> Result<(), NoiseError> {
    if dt.is_finite() && dt > 0.0 {
        Ok(())
    } else {
        Err(NoiseError::TimeStep { value: dt })
    }
}

/// A zero vector, or `None` when the allocation fails, so that oversized
/// requests become errors instead of aborting the process.
fn zeroed(len: usize) -> Option<Vec<f64>> {
    let mut v = Vec::new();
    v.try_reserve_exact(len).ok()?;
    v.resize(len, 0.0);
    Some(v)
}

/// Samples of a multi-channel signal at `0, dt, 2dt, …`, stored sample-major:
/// the values of all channels at one time are contiguous.
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseSignal {
    channels: usize,
    samples: usize,
    data: Vec<f64>,
}

impl NoiseSignal {
    /// A signal from sample-major values: `data[k·channels + i]` is channel
    /// `i` at sample `k`. Useful for disturbances computed elsewhere, or
    /// zeros for a noise-free run.
    ///
    /// # Errors
    ///
    /// [`NoiseError::NoChannels`] when `channels` is 0 and
    /// [`NoiseError::Ragged`] when `data.len()` is not a multiple of it.
    ///
    /// ```
    /// use activeinf_sim::noise::NoiseSignal;
    ///
    /// let w = NoiseSignal::from_sample_major(2, vec![0.0; 20])?;
    /// assert_eq!(w.len(), 10);
    /// # Ok::<(), activeinf_sim::noise::NoiseError>(())
    /// ```
    pub fn from_sample_major(channels: usize, data: Vec<f64>) -> Result<Self, NoiseError> {
        if channels == 0 {
            return Err(NoiseError::NoChannels);
        }
        if !data.len().is_multiple_of(channels) {
            return Err(NoiseError::Ragged { channels, values: data.len() });
        }
        Ok(NoiseSignal { channels, samples: data.len() / channels, data })
    }

    /// Number of channels (at least 1).
    pub fn channels(&self) -> usize {
        self.channels
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.samples
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.samples == 0
    }

    /// The values of all channels at sample `k` (time `k·dt`).
    ///
    /// # Panics
    ///
    /// When `k >= self.len()`; [`get`](Self::get) is the checked form.
    pub fn sample(&self, k: usize) -> &[f64] {
        match self.get(k) {
            Some(values) => values,
            None => panic!("sample {k} out of range: the signal has {} samples", self.samples),
        }
    }

    /// The values of all channels at sample `k`, or `None` past the end.
    pub fn get(&self, k: usize) -> Option<&[f64]> {
        let start = k.checked_mul(self.channels)?;
        self.data.get(start..start + self.channels)
    }

    /// The values of channel `i` at every sample, in time order.
    ///
    /// # Panics
    ///
    /// When `i >= self.channels()`.
    pub fn channel(&self, i: usize) -> impl Iterator<Item = f64> + '_ {
        assert!(i < self.channels, "channel {i} out of range: the signal has {} channels", self.channels);
        self.data.iter().skip(i).step_by(self.channels).copied()
    }

    /// The samples in time order, each a slice of one value per channel.
    pub fn iter(&self) -> impl Iterator<Item = &[f64]> + '_ {
        self.data.chunks_exact(self.channels)
    }

    /// All values, sample-major (`[k·channels + i]`).
    pub fn as_slice(&self) -> &[f64] {
        &self.data
    }
}

/// Why coloured noise could not be generated.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum NoiseError {
    /// `sigma` (or a signal's channel count) is empty.
    NoChannels,
    /// A white-noise standard deviation is not positive and finite.
    Sigma {
        /// Index of the offending channel.
        channel: usize,
        /// The value given.
        value: f64,
    },
    /// The kernel width `s` is not positive and finite.
    Smoothness {
        /// The value given.
        value: f64,
    },
    /// The sampling time `dt` is not positive and finite.
    TimeStep {
        /// The value given.
        value: f64,
    },
    /// A run duration is negative or not finite.
    Duration {
        /// The value given.
        value: f64,
    },
    /// Sample-major data whose length is not a multiple of the channel count.
    Ragged {
        /// The channel count given.
        channels: usize,
        /// The number of values given.
        values: usize,
    },
    /// The signal, the white noise behind it or the kernel does not fit in
    /// memory (`usize::MAX` marks a count that itself overflowed).
    TooLarge {
        /// Channels requested.
        channels: usize,
        /// Samples requested.
        samples: usize,
        /// Kernel taps needed (`2·⌊9s/dt⌋ + 1`).
        taps: usize,
    },
}

impl fmt::Display for NoiseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            NoiseError::NoChannels => {
                write!(f, "no channels: give one white-noise standard deviation per channel")
            }
            NoiseError::Sigma { channel, value } => {
                write!(f, "sigma[{channel}] = {value}: a white-noise standard deviation must be positive and finite")
            }
            NoiseError::Smoothness { value } => {
                write!(f, "smoothness s = {value}: the kernel width must be positive and finite (seconds, e.g. 0.01)")
            }
            NoiseError::TimeStep { value } => {
                write!(f, "dt = {value}: the sampling time must be positive and finite (seconds, e.g. 0.001)")
            }
            NoiseError::Duration { value } => {
                write!(f, "duration T = {value}: a run must last a finite, non-negative number of seconds")
            }
            NoiseError::Ragged { channels, values } => write!(
                f,
                "{values} values do not divide into samples of {channels} channels: \
                 the length must be a multiple of the channel count"
            ),
            NoiseError::TooLarge { channels, samples, taps } => write!(
                f,
                "{samples} samples of {channels} channels with a {taps}-tap kernel do not fit in memory: \
                 use fewer samples, a larger dt or a smaller smoothness"
            ),
        }
    }
}

impl std::error::Error for NoiseError {}

/// SplitMix64, used only to expand a 64-bit seed into a xoshiro256** state.
struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    fn next(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
}

/// xoshiro256** 1.0, with the published jump polynomial.
#[derive(Clone)]
pub(crate) struct Xoshiro256StarStar {
    s: [u64; 4],
}

impl Xoshiro256StarStar {
    /// Consecutive SplitMix64 outputs are distinct, so the state is never
    /// all zero.
    pub(crate) fn from_seed(seed: u64) -> Self {
        let mut mix = SplitMix64 { state: seed };
        Xoshiro256StarStar { s: [mix.next(), mix.next(), mix.next(), mix.next()] }
    }

    fn next(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Advances by 2¹²⁸ steps: streams a jump apart never overlap in practice.
    fn jump(&mut self) {
        const JUMP: [u64; 4] =
            [0x180e_c6d3_3cfd_0aba, 0xd5a6_1266_f0c9_392c, 0xa958_2618_e03f_c9aa, 0x39ab_dc45_29b1_661c];
        let mut acc = [0u64; 4];
        for word in JUMP {
            for bit in 0..64 {
                if word & (1u64 << bit) != 0 {
                    for (a, s) in acc.iter_mut().zip(&self.s) {
                        *a ^= s;
                    }
                }
                self.next();
            }
        }
        self.s = acc;
    }

    /// Uniform on `[0, 1)` with 53 random bits.
    pub(crate) fn next_unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0)
    }
}

/// Standard normal variates by the polar method, which needs only
/// a logarithm and a square root (no sine or cosine) and yields two per
/// accepted pair.
struct Gaussian {
    rng: Xoshiro256StarStar,
    spare: Option<f64>,
}

impl Gaussian {
    fn new(rng: Xoshiro256StarStar) -> Self {
        Gaussian { rng, spare: None }
    }

    fn next(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        loop {
            let u = 2.0 * self.rng.next_unit() - 1.0;
            let v = 2.0 * self.rng.next_unit() - 1.0;
            let q = u * u + v * v;
            if q < 1.0 && q > 0.0 {
                let factor = (-2.0 * ln(q) / q).sqrt();
                self.spare = Some(v * factor);
                return u * factor;
            }
        }
    }
}

/// `ln 2` split so that `k · LN2_HI` is exact for `|k| < 2¹¹`.
const LN2_HI: f64 = 0.6931471803691238;
const LN2_LO: f64 = 1.9082149292705877e-10;

/// Natural logarithm of a positive, normal, finite `x`, to about an ulp,
/// from basic arithmetic only so that it is the same on every platform.
///
/// With `x = 2ᵏ·m`, `m ∈ [√½, √2)`, `f = m − 1` and `s = f/(2 + f)`:
/// `ln m = 2 atanh s = f − f²/2 + s·(f²/2 + R)` with
/// `R = Σₙ 2s²ⁿ/(2n+1)`, which keeps the rounding of `s` out of the leading
/// terms. `|s| ≤ 0.172`, so ten terms of `R` reach below `2⁻⁵³`.
fn ln(x: f64) -> f64 {
    debug_assert!(x.is_normal() && x > 0.0);
    const R: [f64; 10] = [
        2.0 / 3.0,
        2.0 / 5.0,
        2.0 / 7.0,
        2.0 / 9.0,
        2.0 / 11.0,
        2.0 / 13.0,
        2.0 / 15.0,
        2.0 / 17.0,
        2.0 / 19.0,
        2.0 / 21.0,
    ];
    let bits = x.to_bits();
    // Shifting the exponent field by the bits of √½ moves the cut from
    // [1, 2) to [√½, √2), where the series converges fastest.
    let high = (bits >> 32) as u32 + (0x3ff0_0000 - 0x3fe6_a09e);
    let k = (high >> 20) as i32 - 0x3ff;
    let high = (high & 0x000f_ffff) + 0x3fe6_a09e;
    let m = f64::from_bits((u64::from(high) << 32) | (bits & 0xffff_ffff));
    let f = m - 1.0;
    let half_f2 = 0.5 * f * f;
    let s = f / (2.0 + f);
    let z = s * s;
    let mut r = 0.0;
    for &c in R.iter().rev() {
        r = (r + c) * z;
    }
    let k = f64::from(k);
    s * (half_f2 + r) + k * LN2_LO - half_f2 + f + k * LN2_HI
}

/// `eˣ` for `−700 ≤ x ≤ 700`, to about an ulp, from basic arithmetic only.
///
/// `x = k·ln 2 + r` with `|r| ≤ ½ ln 2`; the Taylor series of `eʳ` to `r¹³`
/// leaves a remainder below `2⁻⁵⁶`, and `2ᵏ` is put into the exponent field.
fn exp(x: f64) -> f64 {
    debug_assert!((-700.0..=700.0).contains(&x));
    const INV_LN2: f64 = core::f64::consts::LOG2_E;
    // 1/n! for n = 2..=13, each exactly representable denominator.
    const C: [f64; 12] = [
        1.0 / 2.0,
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 120.0,
        1.0 / 720.0,
        1.0 / 5040.0,
        1.0 / 40320.0,
        1.0 / 362880.0,
        1.0 / 3628800.0,
        1.0 / 39916800.0,
        1.0 / 479001600.0,
        1.0 / 6227020800.0,
    ];
    let k = (x * INV_LN2).round();
    let r = (x - k * LN2_HI) - k * LN2_LO;
    let mut q = 0.0;
    for &c in C.iter().rev() {
        q = q * r + c;
    }
    let er = 1.0 + (r + r * r * q);
    let scale = f64::from_bits(((k as i64 + 1023) as u64) << 52);
    er * scale
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::format;
    use std::string::ToString;
    use std::vec;

    fn mean_square(x: &[f64]) -> f64 {
        x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64
    }

    /// Zero-mean normalised autocorrelation at lag `k`.
    fn autocorrelation(x: &[f64], k: usize) -> f64 {
        let num: f64 = x.iter().zip(&x[k..]).map(|(a, b)| a * b).sum();
        num / x.iter().map(|v| v * v).sum::<f64>()
    }

    fn correlation(x: &[f64], y: &[f64], lag: usize) -> f64 {
        let num: f64 = x.iter().zip(&y[lag..]).map(|(a, b)| a * b).sum();
        num / (x.iter().map(|v| v * v).sum::<f64>() * y.iter().map(|v| v * v).sum::<f64>()).sqrt()
    }

    /// `N / Σ_m ρ(m·dt)²`: the number of independent values a sample of `N`
    /// is worth for second-moment estimates. With `ρ² = exp(−τ²/(2s²))` the
    /// sum is `s√(2π)/dt`.
    fn effective_samples(n: usize, dt: f64, s: f64) -> f64 {
        n as f64 * dt / (s * (2.0 * core::f64::consts::PI).sqrt())
    }

    #[test]
    fn splitmix64_matches_reference_vector() {
        let mut mix = SplitMix64 { state: 1_234_567 };
        let expected =
            [6457827717110365317, 3203168211198807973, 9817491932198370423, 4593380528125082431, 16408922859458223821];
        for e in expected {
            assert_eq!(mix.next(), e);
        }
    }

    #[test]
    fn xoshiro256starstar_matches_reference_vector() {
        let mut rng = Xoshiro256StarStar { s: [1, 2, 3, 4] };
        let expected = [
            11520,
            0,
            1509978240,
            1215971899390074240,
            1216172134540287360,
            607988272756665600,
            16172922978634559625,
            8476171486693032832,
            10595114339597558777,
            2904607092377533576,
        ];
        for e in expected {
            assert_eq!(rng.next(), e);
        }
    }

    #[test]
    fn jump_gives_disjoint_streams() {
        let mut a = Xoshiro256StarStar::from_seed(3);
        let mut b = a.clone();
        b.jump();
        let xs: Vec<u64> = (0..1000).map(|_| a.next()).collect();
        assert!((0..1000).all(|_| !xs.contains(&b.next())));
    }

    #[test]
    fn ln_matches_std_to_an_ulp() {
        let mut rng = Xoshiro256StarStar::from_seed(11);
        let mut worst = 0.0f64;
        let mut check = |x: f64| {
            let (mine, reference) = (ln(x), x.ln());
            let ulp = f64::EPSILON * reference.abs().max(f64::MIN_POSITIVE);
            worst = worst.max((mine - reference).abs() / ulp);
        };
        for _ in 0..100_000 {
            check(rng.next_unit().max(1e-300));
            check(f64::from_bits(rng.next() % 0x7fe0_0000_0000_0000 + 0x0010_0000_0000_0000));
        }
        for x in [1.0, 2.0, 0.5, 1.0 - f64::EPSILON, 1.0 + f64::EPSILON, f64::MIN_POSITIVE, f64::MAX] {
            check(x);
        }
        assert!(ln(1.0) == 0.0);
        assert!(worst <= 1.0, "ln is off by {worst} ulp");
    }

    #[test]
    fn exp_matches_std_to_an_ulp() {
        let mut rng = Xoshiro256StarStar::from_seed(12);
        let mut worst = 0.0f64;
        for i in 0..200_000 {
            let x = if i % 2 == 0 { -40.0 * rng.next_unit() } else { 1400.0 * rng.next_unit() - 700.0 };
            let (mine, reference) = (exp(x), x.exp());
            worst = worst.max((mine - reference).abs() / (f64::EPSILON * reference));
        }
        assert!(exp(0.0) == 1.0);
        assert!(worst <= 1.0, "exp is off by {worst} ulp");
    }

    #[test]
    fn kernel_truncation_loses_negligible_variance() {
        // The lost share Σ_{|j|>K} h_j² / Σ_j h_j², with the tail summed on
        // its own so that its tiny terms are not rounded away.
        let lost = |s: f64, dt: f64| {
            let taps = gaussian_kernel(s, dt).unwrap();
            let half = taps.len() / 2;
            let kept: f64 = taps.iter().map(|h| h * h).sum();
            let scale2 = dt / (s * core::f64::consts::PI.sqrt());
            let mut tail = 0.0;
            for j in half + 1.. {
                let t = j as f64 * dt / s;
                if t * t > 700.0 {
                    break;
                }
                tail += 2.0 * scale2 * exp(-t * t);
            }
            tail / (kept + tail)
        };
        let erfc9 = 4.137_031_746_513_81e-37;
        let bound = 2.0 * exp(-81.0) * (1.0 + 1e-9);
        for ratio in [1e-3, 3.7e-3, 0.01, 0.05, 0.1] {
            let loss = lost(1.0, ratio);
            assert!(loss <= erfc9 * 1.01, "dt/s = {ratio}: lost {loss:e}");
        }
        let mut worst: f64 = 0.0;
        for i in 1..=2000 {
            let ratio = i as f64 / 250.0;
            worst = worst.max(lost(1.0, ratio));
        }
        assert!(worst <= bound, "worst lost share {worst:e} exceeds 2e^-81");
        // The bound is attained, not just respected: with 9s just short of
        // 2dt one tap survives on each side and the next sits right at 9s.
        assert!(lost(1.0, 4.5001) > 0.9 * 2.0 * exp(-81.0));
    }

    #[test]
    fn kernel_has_unit_energy_and_the_documented_reach() {
        for (s, dt, half) in [(0.01, 1e-3, 90), (0.005, 1e-3, 45), (1.0, 0.5, 18), (0.1, 0.7, 1)] {
            let taps = gaussian_kernel(s, dt).unwrap();
            assert_eq!(taps.len(), 2 * half + 1, "s = {s}, dt = {dt}");
            assert!(taps.iter().zip(taps.iter().rev()).all(|(a, b)| a == b));
            if dt <= s / 2.0 {
                let energy: f64 = taps.iter().map(|h| h * h).sum();
                assert!((energy - 1.0).abs() < 1e-14, "s = {s}, dt = {dt}: Σh² = {energy}");
            }
        }
    }

    #[test]
    fn variance_matches_sigma_squared() {
        let (dt, s, n) = (1e-3, 0.005, 200_000);
        let sigma = [0.5, 2.0, 1e-3];
        let w = ColouredNoise { sigma: sigma.to_vec(), smoothness: s, seed: 2020 }.generate(dt, n).unwrap();
        // The estimate's relative standard error is √(2/N_eff) ≈ 1.1 %, so
        // the 5 % band is about 4.5 standard errors wide.
        assert!((2.0 / effective_samples(n, dt, s)).sqrt() < 0.012);
        for (i, sd) in sigma.iter().enumerate() {
            let x: Vec<f64> = w.channel(i).collect();
            let ratio = mean_square(&x) / (sd * sd);
            assert!((ratio - 1.0).abs() < 0.05, "channel {i}: variance / σ² = {ratio}");
            let mean = x.iter().sum::<f64>() / n as f64;
            assert!(mean.abs() < 4.0 * sd / effective_samples(n, dt, s).sqrt(), "channel {i}: mean {mean}");
        }
    }

    #[test]
    fn autocorrelation_is_gaussian() {
        let (dt, s, n) = (1e-3, 0.005, 200_000);
        let w = ColouredNoise { sigma: vec![1.3], smoothness: s, seed: 99 }.generate(dt, n).unwrap();
        let x: Vec<f64> = w.channel(0).collect();
        // The large-sample variance of a sample autocorrelation, evaluated
        // for ρ(τ) = exp(−τ²/(4s²)), gives a standard error rising from 0 at
        // lag 0 to 1/√N_eff at long lags and never above it, so four times
        // 1/√N_eff (≈ 0.032 here) is at least four standard errors at every
        // lag.
        let tolerance = 4.0 / effective_samples(n, dt, s).sqrt();
        for lag in [1, 2, 3, 5, 8, 10, 15, 20, 30] {
            let tau = lag as f64 * dt;
            let expected = (-tau * tau / (4.0 * s * s)).exp();
            let found = autocorrelation(&x, lag);
            assert!((found - expected).abs() < tolerance, "lag {lag}: ρ = {found}, expected {expected} ± {tolerance}");
        }
    }

    #[test]
    fn edge_samples_have_full_variance() {
        // Over many independent seeds, the variance of the first and last
        // samples of a short run. With N = 4000 the estimate's standard error
        // is √(2/N) ≈ 0.022, so ±0.1 is 4.5 of them, while the half kernel of
        // listing B.1 would give 0.5.
        let (runs, samples) = (4000u64, 4);
        let (mut first, mut last) = (Vec::new(), Vec::new());
        for seed in 0..runs {
            let w = ColouredNoise { sigma: vec![1.0], smoothness: 0.005, seed }.generate(1e-3, samples).unwrap();
            first.push(w.sample(0)[0]);
            last.push(w.sample(samples - 1)[0]);
        }
        for (name, x) in [("first", &first), ("last", &last)] {
            let v = mean_square(x);
            assert!((v - 1.0).abs() < 0.1, "{name} sample variance {v}");
        }
    }

    #[test]
    fn same_seed_gives_identical_output() {
        let noise = ColouredNoise { sigma: vec![0.3, 0.7], smoothness: 0.02, seed: 5 };
        let a = noise.generate(1e-3, 3000).unwrap();
        let b = noise.clone().generate(1e-3, 3000).unwrap();
        assert!(a.as_slice().iter().zip(b.as_slice()).all(|(x, y)| x.to_bits() == y.to_bits()));
    }

    #[test]
    fn different_seed_gives_different_output() {
        let a = ColouredNoise { sigma: vec![1.0], smoothness: 0.02, seed: 5 }.generate(1e-3, 3000).unwrap();
        let b = ColouredNoise { sigma: vec![1.0], smoothness: 0.02, seed: 6 }.generate(1e-3, 3000).unwrap();
        let equal = a.as_slice().iter().zip(b.as_slice()).filter(|(x, y)| x == y).count();
        assert_eq!(equal, 0);
    }

    #[test]
    fn output_is_pinned() {
        // Bit patterns of the direct sum's output, so that any change
        // to the generator, the Gaussian method, the kernel or the summation
        // order shows up as a failure instead of silently new noise.
        let w =
            ColouredNoise { sigma: vec![1.0, 0.25], smoothness: 0.01, seed: 2020 }.generate_direct(1e-3, 1000).unwrap();
        let got: Vec<u64> = [w.sample(0), w.sample(1), w.sample(999)].concat().iter().map(|v| v.to_bits()).collect();
        let expected: [u64; 6] = [
            13828172835970221927,
            4594193897437672422,
            13827763317869724476,
            4594766227578027618,
            13814181572427198525,
            13824095963794412130,
        ];
        assert_eq!(got, expected, "{:?}", [w.sample(0), w.sample(1), w.sample(999)].concat());
    }

    /// `max_k |a_k − b_k|` over one channel.
    fn largest_difference(a: &NoiseSignal, b: &NoiseSignal, channel: usize) -> f64 {
        a.channel(channel).zip(b.channel(channel)).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
    }

    /// The white noise of channel `channel` as `generate_direct` reads it.
    fn white(seed: u64, channel: usize, len: usize) -> Vec<f64> {
        let mut stream = Xoshiro256StarStar::from_seed(seed);
        for _ in 0..channel {
            stream.jump();
        }
        let mut gaussian = Gaussian::new(stream);
        (0..len).map(|_| gaussian.next()).collect()
    }

    #[test]
    fn fft_agrees_with_the_direct_sum_within_the_analytic_bound() {
        // Table 5.1's noise (s = 0.1 s, h = 1 ms, 5001 samples), one with
        // several transforms per run, and kernels of a few taps.
        for (sigma, s, dt, samples, seed) in [
            (vec![0.05], 0.1, 1e-3, 5001, 1u64),
            (vec![1.0, 3.0], 0.01, 1e-3, 20_000, 7),
            (vec![2.0], 0.002, 1e-3, 777, 3),
            (vec![1.0], 0.1, 0.7, 50, 9),
        ] {
            let noise = ColouredNoise { sigma: sigma.clone(), smoothness: s, seed };
            let (fast, direct) = (noise.generate(dt, samples).unwrap(), noise.generate_direct(dt, samples).unwrap());
            let taps = gaussian_kernel(s, dt).unwrap();
            let segment = fft_len(taps.len()).unwrap() - taps.len() + 1;
            let kernel_norm = taps.iter().map(|h| h * h).sum::<f64>().sqrt();
            for (channel, &sd) in sigma.iter().enumerate() {
                let w = white(seed, channel, samples + taps.len() - 1);
                let white_norm = w
                    .chunks(2 * segment)
                    .map(|pair| pair.iter().map(|x| x * x).sum::<f64>().sqrt())
                    .fold(0.0, f64::max);
                let magnitude = w
                    .windows(taps.len())
                    .map(|window| window.iter().zip(&taps).map(|(x, h)| (x * h).abs()).sum::<f64>())
                    .fold(0.0, f64::max);
                let bound = fft_error_bound(sd, taps.len(), kernel_norm, white_norm, magnitude);
                let found = largest_difference(&fast, &direct, channel);
                assert!(found <= bound, "s = {s}, dt = {dt}, channel {channel}: {found:e} > bound {bound:e}");
                // The bound says the methods agree far below the signal's size.
                assert!(bound < 1e-8 * sd, "bound {bound:e} for σ = {sd}");
            }
        }
    }

    #[test]
    fn fft_output_is_pinned() {
        // Bit patterns of the FFT path (scalar planner), so that a change of
        // the transform length, the segmentation or the planner shows up.
        let w = ColouredNoise { sigma: vec![1.0, 0.25], smoothness: 0.01, seed: 2020 }.generate(1e-3, 1000).unwrap();
        let got: Vec<u64> = [w.sample(0), w.sample(1), w.sample(999)].concat().iter().map(|v| v.to_bits()).collect();
        let expected: [u64; 6] = [
            13828172835970221931,
            4594193897437672420,
            13827763317869724475,
            4594766227578027614,
            13814181572427198488,
            13824095963794412125,
        ];
        assert_eq!(got, expected, "{:?}", [w.sample(0), w.sample(1), w.sample(999)].concat());
    }

    #[test]
    fn channels_are_uncorrelated() {
        let (dt, s, n) = (1e-3, 0.005, 200_000);
        let w = ColouredNoise { sigma: vec![1.0, 3.0], smoothness: s, seed: 8 }.generate(dt, n).unwrap();
        let (x, y): (Vec<f64>, Vec<f64>) = (w.channel(0).collect(), w.channel(1).collect());
        // For independent channels the cross-correlation at any lag has
        // standard error 1/√N_eff (≈ 0.008 here).
        let tolerance = 4.0 / effective_samples(n, dt, s).sqrt();
        for lag in [0, 3, 10] {
            for (a, b) in [(&x, &y), (&y, &x)] {
                let r = correlation(a, b, lag);
                assert!(r.abs() < tolerance, "lag {lag}: cross-correlation {r}");
            }
        }
    }

    #[test]
    fn longer_run_extends_shorter_run() {
        let noise = ColouredNoise { sigma: vec![1.0, 2.0], smoothness: 0.01, seed: 42 };
        let short = noise.generate(1e-3, 500).unwrap();
        let long = noise.generate(1e-3, 2000).unwrap();
        assert_eq!(short.as_slice(), &long.as_slice()[..short.as_slice().len()]);
    }

    #[test]
    fn channel_depends_only_on_its_own_parameters() {
        let one = ColouredNoise { sigma: vec![1.0], smoothness: 0.01, seed: 42 }.generate(1e-3, 800).unwrap();
        let three =
            ColouredNoise { sigma: vec![2.0, 5.0, 1.0], smoothness: 0.01, seed: 42 }.generate(1e-3, 800).unwrap();
        let (a, b): (Vec<f64>, Vec<f64>) = (one.channel(0).collect(), three.channel(0).collect());
        assert!(a.iter().zip(&b).all(|(x, y)| 2.0 * x == *y));
        assert!(a.iter().zip(three.channel(2)).all(|(x, y)| *x != y));
    }

    #[test]
    fn sample_count_rounds_to_the_nearest_step() {
        assert_eq!(sample_count(1.0, 1e-3), Ok(1001));
        assert_eq!(sample_count(0.3, 0.1), Ok(4));
        assert_eq!(sample_count(0.0, 0.1), Ok(1));
        assert_eq!(sample_count(-1.0, 0.1), Err(NoiseError::Duration { value: -1.0 }));
        assert!(matches!(sample_count(1.0, f64::NAN), Err(NoiseError::TimeStep { .. })));
        assert!(matches!(sample_count(1e300, 1e-300), Err(NoiseError::TooLarge { .. })));
    }

    #[test]
    fn bad_parameters_are_rejected_with_a_reason() {
        let good = ColouredNoise { sigma: vec![1.0, 2.0], smoothness: 0.01, seed: 0 };
        let with = |f: &dyn Fn(&mut ColouredNoise)| {
            let mut n = good.clone();
            f(&mut n);
            n
        };
        let cases: Vec<(ColouredNoise, f64, NoiseError, &str)> = vec![
            (with(&|n| n.sigma.clear()), 1e-3, NoiseError::NoChannels, "no channels"),
            (with(&|n| n.sigma[1] = -0.5), 1e-3, NoiseError::Sigma { channel: 1, value: -0.5 }, "sigma[1] = -0.5"),
            (with(&|n| n.sigma[0] = 0.0), 1e-3, NoiseError::Sigma { channel: 0, value: 0.0 }, "positive and finite"),
            (with(&|n| n.smoothness = 0.0), 1e-3, NoiseError::Smoothness { value: 0.0 }, "smoothness s = 0"),
            (good.clone(), -1e-3, NoiseError::TimeStep { value: -1e-3 }, "dt = -0.001"),
        ];
        for (noise, dt, error, text) in cases {
            let got = noise.generate(dt, 10).unwrap_err();
            assert_eq!(got, error);
            assert!(got.to_string().contains(text), "{got}");
        }
        let inf = with(&|n| n.sigma[0] = f64::INFINITY).generate(1e-3, 10).unwrap_err();
        assert!(matches!(inf, NoiseError::Sigma { channel: 0, .. }));
        let nan = with(&|n| n.smoothness = f64::NAN).generate(1e-3, 10).unwrap_err();
        assert!(matches!(nan, NoiseError::Smoothness { .. }));
        assert!(matches!(good.generate(f64::INFINITY, 10), Err(NoiseError::TimeStep { .. })));
        assert!(matches!(good.generate(1e-3, usize::MAX), Err(NoiseError::TooLarge { .. })));
        assert!(matches!(gaussian_kernel(1.0, 1e-12), Err(NoiseError::TooLarge { .. })));
        let error: &dyn std::error::Error = &NoiseError::NoChannels;
        assert!(!error.to_string().is_empty());
    }

    #[test]
    fn signal_accessors_agree() {
        let w = NoiseSignal::from_sample_major(2, vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]).unwrap();
        assert_eq!((w.channels(), w.len(), w.is_empty()), (2, 3, false));
        assert_eq!(w.sample(1), &[3.0, 4.0]);
        assert_eq!(w.get(3), None);
        assert_eq!(w.channel(1).collect::<Vec<_>>(), vec![2.0, 4.0, 6.0]);
        assert_eq!(w.iter().collect::<Vec<_>>(), vec![&[1.0, 2.0][..], &[3.0, 4.0], &[5.0, 6.0]]);
        assert_eq!(NoiseSignal::from_sample_major(0, vec![]), Err(NoiseError::NoChannels));
        let ragged = NoiseSignal::from_sample_major(2, vec![1.0; 3]).unwrap_err();
        assert_eq!(ragged, NoiseError::Ragged { channels: 2, values: 3 });
        assert!(format!("{ragged}").contains("multiple of the channel count"));
        let empty = ColouredNoise { sigma: vec![1.0], smoothness: 0.01, seed: 0 }.generate(1e-3, 0).unwrap();
        assert!(empty.is_empty() && empty.get(0).is_none());
    }
}
