//! One fully connected layer `y = act(W x + b)` in f32, the kernel of the native policy.
//!
//! Rows of `W` are stored with a stride padded to a multiple of [`LANES`] (zeros in the
//! padding, and zeros in the padded tail of `x`), so every dot product runs over whole
//! chunks of 16 independent partial sums, which the compiler turns into SIMD code. On
//! x86-64 with AVX2 and FMA (detected at run time) the same code is compiled for those
//! instructions with fused multiply-adds.

/// Partial sums per dot product (and the row padding).
pub const LANES: usize = 16;

/// Rounds `n` up to a multiple of [`LANES`].
pub fn padded(n: usize) -> usize {
    n.div_ceil(LANES) * LANES
}

/// A dense layer with padded rows.
#[derive(Clone, Debug)]
pub struct Dense {
    /// Outputs.
    pub outputs: usize,
    stride: usize,
    weights: Vec<f32>,
    bias: Vec<f32>,
}

impl Dense {
    /// A layer from a row-major `(outputs, inputs)` weight matrix and `outputs` biases.
    /// The caller has checked the lengths.
    pub fn new(inputs: usize, outputs: usize, weights: &[f32], bias: &[f32]) -> Self {
        debug_assert_eq!(weights.len(), inputs * outputs);
        debug_assert_eq!(bias.len(), outputs);
        let stride = padded(inputs);
        let mut w = vec![0.0f32; stride * outputs];
        for o in 0..outputs {
            w[o * stride..o * stride + inputs]
                .copy_from_slice(&weights[o * inputs..(o + 1) * inputs]);
        }
        Self {
            outputs,
            stride,
            weights: w,
            bias: bias.to_vec(),
        }
    }

    /// `y[..outputs] = W x + b`, then ReLU if `relu`. `x` has at least `padded(inputs)`
    /// entries (zeros past `inputs`); `y` at least `outputs`.
    pub fn forward(&self, x: &[f32], y: &mut [f32], relu: bool) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU supports the features `forward_avx2_fma` is compiled for
            // (checked on the line above).
            #[allow(unsafe_code)]
            unsafe {
                return self.forward_avx2_fma(x, y, relu);
            }
        }
        self.forward_generic::<false>(x, y, relu);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn forward_avx2_fma(&self, x: &[f32], y: &mut [f32], relu: bool) {
        self.forward_generic::<true>(x, y, relu);
    }

    #[inline(always)]
    fn forward_generic<const FMA: bool>(&self, x: &[f32], y: &mut [f32], relu: bool) {
        let x = &x[..self.stride];
        for (o, row) in self.weights.chunks_exact(self.stride).enumerate() {
            let mut acc = [0.0f32; LANES];
            for (w, v) in row.chunks_exact(LANES).zip(x.chunks_exact(LANES)) {
                for k in 0..LANES {
                    acc[k] = if FMA {
                        w[k].mul_add(v[k], acc[k])
                    } else {
                        acc[k] + w[k] * v[k]
                    };
                }
            }
            // pairwise reduction of the partial sums
            let mut width = LANES / 2;
            while width > 0 {
                for k in 0..width {
                    acc[k] += acc[k + width];
                }
                width /= 2;
            }
            let s = acc[0] + self.bias[o];
            y[o] = if relu { s.max(0.0) } else { s };
        }
    }
}
