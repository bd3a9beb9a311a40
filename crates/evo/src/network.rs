//! The controller: a fully connected network with one hidden layer, tanh on hidden and
//! output units, with biases (docs/model.md). Its [`Kind`] (`controller.kind`):
//!
//! - `ffnn` (the study's): feed-forward. Genome order: hidden weights row by row
//!   (`hidden × inputs`, row h holds the weights into hidden unit h), hidden biases
//!   (`hidden`), output weights row by row (`outputs × hidden`), output biases
//!   (`outputs`). For 21-8-2 that is 168 + 8 + 16 + 2 = 194 genes.
//! - `elman`: the hidden layer also reads its own previous activations (context units,
//!   zero at the start of an episode): h(t) = tanh(W x(t) + R h(t−1) + b). Genes: hidden
//!   weights, then recurrent weights row by row (`hidden × hidden`, row h into unit h),
//!   then as `ffnn` (21-8-2: 258 genes).
//! - `ctrnn`: a continuous-time recurrent hidden layer (Beer 1995) with state s (zero at
//!   the start), integrated by one forward-Euler step per control step:
//!   s ← s + (−s + W x + R tanh(s + θ)) / τ, hidden outputs h = tanh(s + θ), where the
//!   time constant τ_h = 10^(1 + tanh g_h) control periods lies in (1, 100) — 0.1 s to
//!   10 s at 10 Hz — so the Euler step (1/τ ≤ 1) never overshoots. Genes: hidden (input)
//!   weights, recurrent weights (as `elman`), biases θ, time-constant genes g, then the
//!   output layer as `ffnn` (21-8-2: 266 genes).
//!
//! - `arbitrated` (after Hiraga et al. 2018: evolved subtask controllers plus an
//!   arbitrator): two fixed subtask networks — the dropper's and the collector's, in that
//!   order, from a finished study ([`Subtasks`]) — and an evolved feed-forward arbitrator
//!   network `inputs`-`hidden`-2 reading the same inputs. Each control step all three run
//!   on the step's inputs (so recurrent subtask networks keep their state whichever is
//!   chosen); the arbitrator's two outputs score the subtask controllers and the motor
//!   outputs are those of the higher-scoring one (a tie chooses the dropper's). The genome
//!   holds the arbitrator only, in `ffnn` order (21-8-2: 194 genes); the subtask networks
//!   are not evolved. Built with [`Network::arbitrated`] (or [`Controller::network`]).
//!
//! A network carries its recurrent state; [`Network::new`] starts it at zero, so a fresh
//! network per episode (as every evaluation and replay makes) starts every episode alike.
//!
//! Speed: the study's 21-8-2 layout runs with compile-time sizes; on x86-64 Linux (glibc) CPUs with
//! FMA and AVX2 it runs in a copy compiled for those features (chosen at run time, the
//! shipped build stays generic), whose `exp` is glibc's own algorithm written out inline
//! (see [`glibc_exp`]) — the same results as calling glibc, without the call — and whose
//! eight hidden units go through that `exp` and tanh four at a time (AVX2, every lane the
//! same operations as the scalar code, so the same bits).

use crate::genome::{Genome, GenomeError};

/// `controller.kind`: how the hidden layer works (module docs).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "kebab-case")]
pub enum Kind {
    /// Feed-forward (the study's controller).
    #[default]
    Ffnn,
    /// Elman network: the hidden layer reads its previous activations.
    Elman,
    /// Continuous-time recurrent hidden layer, one Euler step per control step.
    Ctrnn,
    /// An evolved feed-forward arbitrator choosing between two fixed subtask networks.
    Arbitrated,
}

impl Kind {
    /// The name in configuration files and genome headers.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Ffnn => "ffnn",
            Kind::Elman => "elman",
            Kind::Ctrnn => "ctrnn",
            Kind::Arbitrated => "arbitrated",
        }
    }
}

/// Sizes of the network's layers, and its kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Layout {
    /// Input units.
    pub inputs: usize,
    /// Hidden units.
    pub hidden: usize,
    /// Output units.
    pub outputs: usize,
    /// How the hidden layer works.
    #[serde(default)]
    pub kind: Kind,
}

impl Layout {
    /// The study's controller: 21 → 8 → 2.
    pub const SPEC: Layout = Layout {
        inputs: 21,
        hidden: 8,
        outputs: 2,
        kind: Kind::Ffnn,
    };

    /// A feed-forward layout.
    pub const fn ffnn(inputs: usize, hidden: usize, outputs: usize) -> Layout {
        Layout {
            inputs,
            hidden,
            outputs,
            kind: Kind::Ffnn,
        }
    }

    /// Genome length for this layout.
    pub fn genome_len(&self) -> usize {
        let ff =
            self.hidden * self.inputs + self.hidden + self.outputs * self.hidden + self.outputs;
        match self.kind {
            Kind::Ffnn | Kind::Arbitrated => ff,
            Kind::Elman => ff + self.hidden * self.hidden,
            Kind::Ctrnn => ff + self.hidden * self.hidden + self.hidden,
        }
    }

    /// One-line description of the kind and gene order, for file headers and manifests.
    pub fn describe(&self) -> String {
        let (i, h, o, n) = (self.inputs, self.hidden, self.outputs, self.genome_len());
        match self.kind {
            Kind::Ffnn => {}
            Kind::Arbitrated => {
                return format!(
                    "{i}-{h}-{o} arbitrator network, {n} genes: hidden weights row by row ({h}x{i}), hidden biases ({h}), output weights row by row ({o}x{h}), output biases ({o}); outputs score the subtask controllers (dropper, collector)"
                )
            }
            Kind::Elman => {
                return format!(
                    "{i}-{h}-{o} elman network, {n} genes: hidden weights row by row ({h}x{i}), recurrent weights row by row ({h}x{h}), hidden biases ({h}), output weights row by row ({o}x{h}), output biases ({o})"
                )
            }
            Kind::Ctrnn => {
                return format!(
                    "{i}-{h}-{o} ctrnn network, {n} genes: hidden weights row by row ({h}x{i}), recurrent weights row by row ({h}x{h}), hidden biases ({h}), time-constant genes ({h}), output weights row by row ({o}x{h}), output biases ({o})"
                )
            }
        }
        format!(
            "{}-{}-{} tanh network, {} genes: hidden weights row by row ({}x{}), hidden biases ({}), output weights row by row ({}x{}), output biases ({})",
            self.inputs,
            self.hidden,
            self.outputs,
            self.genome_len(),
            self.hidden,
            self.inputs,
            self.hidden,
            self.outputs,
            self.hidden,
            self.outputs
        )
    }
}

impl Layout {
    /// The layout a [`Layout::describe`] line names, read from its start
    /// (`I-H-O KIND network, N genes`: KIND `tanh`, `elman`, `ctrnn` or `arbitrator`);
    /// `None` if the line is not such a description or its gene count does not match.
    pub fn from_description(line: &str) -> Option<Layout> {
        let (shape, rest) = line.trim().split_once(' ')?;
        let (kind, rest) = rest.split_once(" network, ")?;
        let genes: usize = rest.split_once(" genes")?.0.parse().ok()?;
        let kind = match kind {
            "tanh" => Kind::Ffnn,
            "elman" => Kind::Elman,
            "ctrnn" => Kind::Ctrnn,
            "arbitrator" => Kind::Arbitrated,
            _ => return None,
        };
        let mut sizes = shape.split('-').map(|v| v.parse::<usize>().ok());
        let (inputs, hidden, outputs) = (sizes.next()??, sizes.next()??, sizes.next()??);
        if sizes.next().is_some() {
            return None;
        }
        let layout = Layout {
            inputs,
            hidden,
            outputs,
            kind,
        };
        (layout.genome_len() == genes).then_some(layout)
    }
}

/// tanh(x) = 1 − 2 / (e^{2x} + 1): one `exp` instead of libm's `expm1`-based `tanh`,
/// about twice as fast; absolute error below 4.5e-16 (tested), saturating exactly at ±1.
#[inline]
pub fn tanh(x: f64) -> f64 {
    1.0 - 2.0 / ((2.0 * x).exp() + 1.0)
}

/// glibc's `exp` (its FMA variant, which glibc ≥ 2.28 selects on CPUs with FMA and AVX2),
/// inline: the algorithm of ARM's optimized-routines (Szabolcs Nagy; MIT OR Apache-2.0
/// WITH LLVM-exception), with its constants and its 2^(i/128) table, and the four fused
/// multiply-adds exactly where glibc's compiled code has them, so the results are the same
/// bits (tested against `f64::exp` over millions of arguments). Arguments outside
/// [2^−54, 512) in magnitude (tiny, huge, infinite, NaN) go to `f64::exp` itself.
#[cfg(all(target_arch = "x86_64", target_os = "linux", target_env = "gnu"))]
pub mod glibc_exp {
    const INV_LN2_N: f64 = f64::from_bits(0x40671547652b82fe);
    const NEG_LN2_HI_N: f64 = f64::from_bits(0xbf762e42fefa0000);
    const NEG_LN2_LO_N: f64 = f64::from_bits(0xbd0cf79abc9e3b3a);
    const C2: f64 = f64::from_bits(0x3fdffffffffffdbd);
    const C3: f64 = f64::from_bits(0x3fc555555555543c);
    const C4: f64 = f64::from_bits(0x3fa55555cf172b91);
    const C5: f64 = f64::from_bits(0x3f81111167a4d017);
    const SHIFT: f64 = f64::from_bits(0x4338000000000000);

    /// Whether [`exp`] may be called and is glibc's `exp` bit for bit: the CPU has the
    /// x86-64-v3 features (`cpu::has_v3`), which include FMA and AVX2, where glibc runs
    /// its FMA variant.
    pub fn available() -> bool {
        cpu::has_v3()
    }

    /// e^x, bit for bit as glibc's `exp` on a CPU where [`available`] holds.
    ///
    /// # Safety
    /// The CPU must support FMA ([`available`]).
    #[target_feature(enable = "fma")]
    #[inline]
    pub unsafe fn exp(x: f64) -> f64 {
        exp_portable(x)
    }

    /// The same function on any CPU: `mul_add` is always one correctly rounded fused
    /// multiply-add (in software without FMA, so slowly). Used by the tests.
    #[inline(always)]
    pub fn exp_portable(x: f64) -> f64 {
        let abstop = (x.to_bits() >> 52) & 0x7ff;
        if abstop.wrapping_sub(969) >= 63 {
            return x.exp();
        }
        // x = k ln2/128 + r, |r| ≤ ln2/256; e^x = 2^(k/128) e^r.
        let kd = x.mul_add(INV_LN2_N, SHIFT);
        let ki = kd.to_bits();
        let kd = kd - SHIFT;
        let r = kd.mul_add(NEG_LN2_HI_N, x);
        let r = kd.mul_add(NEG_LN2_LO_N, r);
        let idx = 2 * (ki % 128) as usize;
        let tail = f64::from_bits(TABLE[idx]);
        let scale = f64::from_bits(TABLE[idx + 1].wrapping_add(ki << 45));
        let r2 = r * r;
        let low = r.mul_add(C3, C2).mul_add(r2, tail + r);
        let tmp = (r2 * r2).mul_add(r.mul_add(C5, C4), low);
        scale.mul_add(tmp, scale)
    }

    /// tanh as [`super::tanh`], with the inline [`exp`].
    ///
    /// # Safety
    /// As [`exp`].
    #[target_feature(enable = "fma")]
    #[inline]
    pub unsafe fn tanh(x: f64) -> f64 {
        1.0 - 2.0 / (exp(2.0 * x) + 1.0)
    }

    /// [`tanh`] of four numbers at once (AVX2): every lane runs exactly the scalar
    /// operations (the same fused multiply-adds, table entries, division and
    /// subtractions), so each lane is the same bits as [`tanh`] of it. If any lane's
    /// `exp` argument is outside the inline range, all four go through [`tanh`].
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    pub unsafe fn tanh4(x: [f64; 4]) -> [f64; 4] {
        use std::arch::x86_64::*;
        let v = _mm256_loadu_pd(x.as_ptr());
        let y = _mm256_mul_pd(v, _mm256_set1_pd(2.0));
        // |y| in [2^-54, 512): the exponent range `exp_portable` computes inline (NaN
        // fails both comparisons).
        let a = _mm256_andnot_pd(_mm256_set1_pd(-0.0), y);
        let lo = _mm256_cmp_pd::<_CMP_GE_OQ>(a, _mm256_set1_pd(f64::from_bits(969 << 52)));
        let hi = _mm256_cmp_pd::<_CMP_LT_OQ>(a, _mm256_set1_pd(512.0));
        if _mm256_movemask_pd(_mm256_and_pd(lo, hi)) != 0b1111 {
            return x.map(|x| tanh(x));
        }
        let shift = _mm256_set1_pd(SHIFT);
        let kd = _mm256_fmadd_pd(y, _mm256_set1_pd(INV_LN2_N), shift);
        let ki = _mm256_castpd_si256(kd);
        let kd = _mm256_sub_pd(kd, shift);
        let r = _mm256_fmadd_pd(kd, _mm256_set1_pd(NEG_LN2_HI_N), y);
        let r = _mm256_fmadd_pd(kd, _mm256_set1_pd(NEG_LN2_LO_N), r);
        let idx = _mm256_slli_epi64::<1>(_mm256_and_si256(ki, _mm256_set1_epi64x(127)));
        let table = TABLE.as_ptr() as *const i64;
        let tail = _mm256_castsi256_pd(_mm256_i64gather_epi64::<8>(table, idx));
        let top = _mm256_i64gather_epi64::<8>(table.add(1), idx);
        let scale = _mm256_castsi256_pd(_mm256_add_epi64(top, _mm256_slli_epi64::<45>(ki)));
        let r2 = _mm256_mul_pd(r, r);
        let low = _mm256_fmadd_pd(
            _mm256_fmadd_pd(r, _mm256_set1_pd(C3), _mm256_set1_pd(C2)),
            r2,
            _mm256_add_pd(tail, r),
        );
        let tmp = _mm256_fmadd_pd(
            _mm256_mul_pd(r2, r2),
            _mm256_fmadd_pd(r, _mm256_set1_pd(C5), _mm256_set1_pd(C4)),
            low,
        );
        let e = _mm256_fmadd_pd(scale, tmp, scale);
        let one = _mm256_set1_pd(1.0);
        let t = _mm256_sub_pd(
            one,
            _mm256_div_pd(_mm256_set1_pd(2.0), _mm256_add_pd(e, one)),
        );
        let mut out = [0.0; 4];
        _mm256_storeu_pd(out.as_mut_ptr(), t);
        out
    }

    /// Pairs (tail bits, 2^(i/128) bits − (i << 45)), i = 0..128.
    #[rustfmt::skip]
    static TABLE: [u64; 256] = [
        0x0000000000000000, 0x3ff0000000000000, 0x3c9b3b4f1a88bf6e, 0x3feff63da9fb3335,
        0xbc7160139cd8dc5d, 0x3fefec9a3e778061, 0xbc905e7a108766d1, 0x3fefe315e86e7f85,
        0x3c8cd2523567f613, 0x3fefd9b0d3158574, 0xbc8bce8023f98efa, 0x3fefd06b29ddf6de,
        0x3c60f74e61e6c861, 0x3fefc74518759bc8, 0x3c90a3e45b33d399, 0x3fefbe3ecac6f383,
        0x3c979aa65d837b6d, 0x3fefb5586cf9890f, 0x3c8eb51a92fdeffc, 0x3fefac922b7247f7,
        0x3c3ebe3d702f9cd1, 0x3fefa3ec32d3d1a2, 0xbc6a033489906e0b, 0x3fef9b66affed31b,
        0xbc9556522a2fbd0e, 0x3fef9301d0125b51, 0xbc5080ef8c4eea55, 0x3fef8abdc06c31cc,
        0xbc91c923b9d5f416, 0x3fef829aaea92de0, 0x3c80d3e3e95c55af, 0x3fef7a98c8a58e51,
        0xbc801b15eaa59348, 0x3fef72b83c7d517b, 0xbc8f1ff055de323d, 0x3fef6af9388c8dea,
        0x3c8b898c3f1353bf, 0x3fef635beb6fcb75, 0xbc96d99c7611eb26, 0x3fef5be084045cd4,
        0x3c9aecf73e3a2f60, 0x3fef54873168b9aa, 0xbc8fe782cb86389d, 0x3fef4d5022fcd91d,
        0x3c8a6f4144a6c38d, 0x3fef463b88628cd6, 0x3c807a05b0e4047d, 0x3fef3f49917ddc96,
        0x3c968efde3a8a894, 0x3fef387a6e756238, 0x3c875e18f274487d, 0x3fef31ce4fb2a63f,
        0x3c80472b981fe7f2, 0x3fef2b4565e27cdd, 0xbc96b87b3f71085e, 0x3fef24dfe1f56381,
        0x3c82f7e16d09ab31, 0x3fef1e9df51fdee1, 0xbc3d219b1a6fbffa, 0x3fef187fd0dad990,
        0x3c8b3782720c0ab4, 0x3fef1285a6e4030b, 0x3c6e149289cecb8f, 0x3fef0cafa93e2f56,
        0x3c834d754db0abb6, 0x3fef06fe0a31b715, 0x3c864201e2ac744c, 0x3fef0170fc4cd831,
        0x3c8fdd395dd3f84a, 0x3feefc08b26416ff, 0xbc86a3803b8e5b04, 0x3feef6c55f929ff1,
        0xbc924aedcc4b5068, 0x3feef1a7373aa9cb, 0xbc9907f81b512d8e, 0x3feeecae6d05d866,
        0xbc71d1e83e9436d2, 0x3feee7db34e59ff7, 0xbc991919b3ce1b15, 0x3feee32dc313a8e5,
        0x3c859f48a72a4c6d, 0x3feedea64c123422, 0xbc9312607a28698a, 0x3feeda4504ac801c,
        0xbc58a78f4817895b, 0x3feed60a21f72e2a, 0xbc7c2c9b67499a1b, 0x3feed1f5d950a897,
        0x3c4363ed60c2ac11, 0x3feece086061892d, 0x3c9666093b0664ef, 0x3feeca41ed1d0057,
        0x3c6ecce1daa10379, 0x3feec6a2b5c13cd0, 0x3c93ff8e3f0f1230, 0x3feec32af0d7d3de,
        0x3c7690cebb7aafb0, 0x3feebfdad5362a27, 0x3c931dbdeb54e077, 0x3feebcb299fddd0d,
        0xbc8f94340071a38e, 0x3feeb9b2769d2ca7, 0xbc87deccdc93a349, 0x3feeb6daa2cf6642,
        0xbc78dec6bd0f385f, 0x3feeb42b569d4f82, 0xbc861246ec7b5cf6, 0x3feeb1a4ca5d920f,
        0x3c93350518fdd78e, 0x3feeaf4736b527da, 0x3c7b98b72f8a9b05, 0x3feead12d497c7fd,
        0x3c9063e1e21c5409, 0x3feeab07dd485429, 0x3c34c7855019c6ea, 0x3feea9268a5946b7,
        0x3c9432e62b64c035, 0x3feea76f15ad2148, 0xbc8ce44a6199769f, 0x3feea5e1b976dc09,
        0xbc8c33c53bef4da8, 0x3feea47eb03a5585, 0xbc845378892be9ae, 0x3feea34634ccc320,
        0xbc93cedd78565858, 0x3feea23882552225, 0x3c5710aa807e1964, 0x3feea155d44ca973,
        0xbc93b3efbf5e2228, 0x3feea09e667f3bcd, 0xbc6a12ad8734b982, 0x3feea012750bdabf,
        0xbc6367efb86da9ee, 0x3fee9fb23c651a2f, 0xbc80dc3d54e08851, 0x3fee9f7df9519484,
        0xbc781f647e5a3ecf, 0x3fee9f75e8ec5f74, 0xbc86ee4ac08b7db0, 0x3fee9f9a48a58174,
        0xbc8619321e55e68a, 0x3fee9feb564267c9, 0x3c909ccb5e09d4d3, 0x3feea0694fde5d3f,
        0xbc7b32dcb94da51d, 0x3feea11473eb0187, 0x3c94ecfd5467c06b, 0x3feea1ed0130c132,
        0x3c65ebe1abd66c55, 0x3feea2f336cf4e62, 0xbc88a1c52fb3cf42, 0x3feea427543e1a12,
        0xbc9369b6f13b3734, 0x3feea589994cce13, 0xbc805e843a19ff1e, 0x3feea71a4623c7ad,
        0xbc94d450d872576e, 0x3feea8d99b4492ed, 0x3c90ad675b0e8a00, 0x3feeaac7d98a6699,
        0x3c8db72fc1f0eab4, 0x3feeace5422aa0db, 0xbc65b6609cc5e7ff, 0x3feeaf3216b5448c,
        0x3c7bf68359f35f44, 0x3feeb1ae99157736, 0xbc93091fa71e3d83, 0x3feeb45b0b91ffc6,
        0xbc5da9b88b6c1e29, 0x3feeb737b0cdc5e5, 0xbc6c23f97c90b959, 0x3feeba44cbc8520f,
        0xbc92434322f4f9aa, 0x3feebd829fde4e50, 0xbc85ca6cd7668e4b, 0x3feec0f170ca07ba,
        0x3c71affc2b91ce27, 0x3feec49182a3f090, 0x3c6dd235e10a73bb, 0x3feec86319e32323,
        0xbc87c50422622263, 0x3feecc667b5de565, 0x3c8b1c86e3e231d5, 0x3feed09bec4a2d33,
        0xbc91bbd1d3bcbb15, 0x3feed503b23e255d, 0x3c90cc319cee31d2, 0x3feed99e1330b358,
        0x3c8469846e735ab3, 0x3feede6b5579fdbf, 0xbc82dfcd978e9db4, 0x3feee36bbfd3f37a,
        0x3c8c1a7792cb3387, 0x3feee89f995ad3ad, 0xbc907b8f4ad1d9fa, 0x3feeee07298db666,
        0xbc55c3d956dcaeba, 0x3feef3a2b84f15fb, 0xbc90a40e3da6f640, 0x3feef9728de5593a,
        0xbc68d6f438ad9334, 0x3feeff76f2fb5e47, 0xbc91eee26b588a35, 0x3fef05b030a1064a,
        0x3c74ffd70a5fddcd, 0x3fef0c1e904bc1d2, 0xbc91bdfbfa9298ac, 0x3fef12c25bd71e09,
        0x3c736eae30af0cb3, 0x3fef199bdd85529c, 0x3c8ee3325c9ffd94, 0x3fef20ab5fffd07a,
        0x3c84e08fd10959ac, 0x3fef27f12e57d14b, 0x3c63cdaf384e1a67, 0x3fef2f6d9406e7b5,
        0x3c676b2c6c921968, 0x3fef3720dcef9069, 0xbc808a1883ccb5d2, 0x3fef3f0b555dc3fa,
        0xbc8fad5d3ffffa6f, 0x3fef472d4a07897c, 0xbc900dae3875a949, 0x3fef4f87080d89f2,
        0x3c74a385a63d07a7, 0x3fef5818dcfba487, 0xbc82919e2040220f, 0x3fef60e316c98398,
        0x3c8e5a50d5c192ac, 0x3fef69e603db3285, 0x3c843a59ac016b4b, 0x3fef7321f301b460,
        0xbc82d52107b43e1f, 0x3fef7c97337b9b5f, 0xbc892ab93b470dc9, 0x3fef864614f5a129,
        0x3c74b604603a88d3, 0x3fef902ee78b3ff6, 0x3c83c5ec519d7271, 0x3fef9a51fbc74c83,
        0xbc8ff7128fd391f0, 0x3fefa4afa2a490da, 0xbc8dae98e223747d, 0x3fefaf482d8e67f1,
        0x3c8ec3bc41aa2008, 0x3fefba1bee615a27, 0x3c842b94c3a9eb32, 0x3fefc52b376bba97,
        0x3c8a64a931d185ee, 0x3fefd0765b6e4540, 0xbc8e37bae43be3ed, 0x3fefdbfdad9cbe14,
        0x3c77893b4d91cd9d, 0x3fefe7c1819e90d8, 0x3c5305c14160cc89, 0x3feff3c22b8f71f1,
    ];
}

/// A network ready to run. Weights are stored input-major (transposed from the genome
/// order) so the hidden layer is computed as independent per-unit sums that vectorise;
/// each unit still sums its inputs in genome order, so results equal the textbook loop.
#[derive(Clone, Debug)]
pub struct Network {
    layout: Layout,
    /// Hidden weights, input-major: `hw_t[j * hidden + h]` = weight from input j to unit h.
    hw_t: Vec<f64>,
    hb: Vec<f64>,
    /// Output weights, hidden-major: `ow_t[h * outputs + o]`.
    ow_t: Vec<f64>,
    ob: Vec<f64>,
    hidden: Vec<f64>,
    /// Recurrent weights, row-major (`rec[h * hidden + k]` = weight from unit k's previous
    /// output into unit h); empty for `ffnn`.
    rec: Vec<f64>,
    /// `ctrnn`: 1/τ per hidden unit.
    rate: Vec<f64>,
    /// Recurrent state: `elman` the previous hidden activations, `ctrnn` the unit
    /// states s; zero at construction.
    state: Vec<f64>,
    /// `ctrnn`: the units' outputs tanh(s + θ) of the current state (what the next step's
    /// recurrent term reads; the last step computed them); empty for other kinds.
    unit_out: Vec<f64>,
    /// The CPU runs [`glibc_exp`] and the FMA/AVX2 copy (checked once, at construction).
    fma: bool,
    /// `arbitrated`: the arbitrator and the subtask networks (the fields above are then
    /// empty); `None` for every other kind.
    arbitration: Option<Box<Arbitration>>,
}

/// The outputs tanh(s + θ) of `ctrnn` units in state `state` with biases `theta`.
fn ctrnn_outputs(state: &[f64], theta: &[f64]) -> Vec<f64> {
    state.iter().zip(theta).map(|(s, b)| tanh(s + b)).collect()
}

/// The fixed subtask controllers of an `arbitrated` controller: the dropper's and the
/// collector's networks (module docs), as built from their genomes (fresh state).
#[derive(Clone, Debug)]
pub struct Subtasks {
    /// Subtask networks in arbitrator-output order: dropper, collector.
    nets: [Network; 2],
}

impl Subtasks {
    /// The subtask controllers; both must read the same inputs and drive the same motor
    /// outputs, and neither may itself be arbitrated.
    pub fn new(dropper: Network, collector: Network) -> Result<Subtasks, GenomeError> {
        for (name, n) in [("dropper", &dropper), ("collector", &collector)] {
            if n.layout.kind == Kind::Arbitrated {
                return Err(GenomeError::Subtask(format!(
                    "the {name} controller is itself arbitrated"
                )));
            }
        }
        let (d, c) = (dropper.layout, collector.layout);
        if (d.inputs, d.outputs) != (c.inputs, c.outputs) {
            return Err(GenomeError::Subtask(format!(
                "the dropper network has {} inputs and {} outputs, the collector's {} and {}",
                d.inputs, d.outputs, c.inputs, c.outputs
            )));
        }
        Ok(Subtasks {
            nets: [dropper, collector],
        })
    }

    /// The subtask networks' layouts (dropper, collector).
    pub fn layouts(&self) -> [Layout; 2] {
        [self.nets[0].layout, self.nets[1].layout]
    }
}

/// An arbitrated controller's parts ([`Network::arbitrated`]).
#[derive(Clone, Debug)]
struct Arbitration {
    /// The evolved arbitrator: a feed-forward network with one output per subtask.
    arbitrator: Network,
    subtasks: Subtasks,
    /// The subtask networks' motor outputs of the last step.
    motor: [Vec<f64>; 2],
    /// The subtask chosen in the last step (0 dropper, 1 collector).
    choice: usize,
}

/// What builds a controller from a genome: its layout and, for `arbitrated`, the shared
/// subtask controllers. Cheap to clone.
#[derive(Clone, Debug)]
pub struct Controller {
    /// The evolved network's layout (for `arbitrated`: the arbitrator's).
    pub layout: Layout,
    /// The subtask controllers of an `arbitrated` layout (`None` otherwise).
    pub subtasks: Option<std::sync::Arc<Subtasks>>,
}

impl From<Layout> for Controller {
    fn from(layout: Layout) -> Controller {
        Controller::plain(layout)
    }
}

impl Controller {
    /// A controller of a kind without subtasks.
    pub fn plain(layout: Layout) -> Controller {
        Controller {
            layout,
            subtasks: None,
        }
    }

    /// The network of `genome`: [`Network::new`], or [`Network::arbitrated`] with the
    /// subtask controllers.
    pub fn network(&self, genome: &Genome) -> Result<Network, GenomeError> {
        match (&self.subtasks, self.layout.kind) {
            (Some(s), Kind::Arbitrated) => Network::arbitrated(self.layout, genome, s),
            _ => Network::new(self.layout, genome),
        }
    }
}

impl Network {
    /// A network with `genome`'s weights; fails if the length does not match `layout`, or
    /// if the layout is `arbitrated` (which needs [`Network::arbitrated`]).
    pub fn new(layout: Layout, genome: &Genome) -> Result<Network, GenomeError> {
        if layout.kind == Kind::Arbitrated {
            return Err(GenomeError::NoSubtasks);
        }
        if genome.len() != layout.genome_len() {
            return Err(GenomeError::WrongLength {
                expected: layout.genome_len(),
                found: genome.len(),
            });
        }
        let Layout {
            inputs,
            hidden,
            outputs,
            kind,
        } = layout;
        let (hw, rest) = genome.0.split_at(hidden * inputs);
        let (rec, rest) = match kind {
            Kind::Ffnn | Kind::Arbitrated => rest.split_at(0),
            Kind::Elman | Kind::Ctrnn => rest.split_at(hidden * hidden),
        };
        let (hb, rest) = rest.split_at(hidden);
        let (tau_genes, rest) = match kind {
            Kind::Ctrnn => rest.split_at(hidden),
            Kind::Ffnn | Kind::Elman | Kind::Arbitrated => rest.split_at(0),
        };
        let (ow, ob) = rest.split_at(outputs * hidden);
        let mut hw_t = vec![0.0; hidden * inputs];
        for h in 0..hidden {
            for j in 0..inputs {
                hw_t[j * hidden + h] = hw[h * inputs + j];
            }
        }
        let mut ow_t = vec![0.0; outputs * hidden];
        for o in 0..outputs {
            for h in 0..hidden {
                ow_t[h * outputs + o] = ow[o * hidden + h];
            }
        }
        Ok(Network {
            layout,
            hw_t,
            hb: hb.to_vec(),
            ow_t,
            ob: ob.to_vec(),
            hidden: vec![0.0; hidden],
            rec: rec.to_vec(),
            rate: tau_genes
                .iter()
                .map(|&g| 1.0 / 10f64.powf(1.0 + tanh(g)))
                .collect(),
            state: if kind == Kind::Ffnn {
                Vec::new()
            } else {
                vec![0.0; hidden]
            },
            unit_out: Vec::new(),
            fma: cfg!(all(target_os = "linux", target_env = "gnu")) && cpu::has_v3(),
            arbitration: None,
        }
        .with_fresh_unit_outputs())
    }

    /// Sets `unit_out` to the outputs of the current (zero) `ctrnn` state.
    fn with_fresh_unit_outputs(mut self) -> Self {
        if self.layout.kind == Kind::Ctrnn {
            self.unit_out = ctrnn_outputs(&self.state, &self.hb);
        }
        self
    }

    /// An `arbitrated` controller (module docs): `genome` is the arbitrator's, a
    /// feed-forward network of `layout`'s sizes whose `outputs` (2) score the subtask
    /// controllers; the subtask networks are copied (fresh state) from `subtasks`. Fails
    /// if the layout is not `arbitrated`, the genome's length does not match, or the
    /// subtask networks do not read `layout.inputs` inputs.
    pub fn arbitrated(
        layout: Layout,
        genome: &Genome,
        subtasks: &Subtasks,
    ) -> Result<Network, GenomeError> {
        if layout.kind != Kind::Arbitrated {
            return Err(GenomeError::Subtask(format!(
                "a {} controller has no subtask controllers",
                layout.kind.name()
            )));
        }
        let [d, _] = subtasks.layouts();
        if d.inputs != layout.inputs || layout.outputs != subtasks.nets.len() {
            return Err(GenomeError::Subtask(format!(
                "the arbitrator reads {} inputs and scores {} subtasks; the subtask networks read {} inputs and there are {}",
                layout.inputs,
                layout.outputs,
                d.inputs,
                subtasks.nets.len()
            )));
        }
        let arbitrator = Network::new(
            Layout {
                kind: Kind::Ffnn,
                ..layout
            },
            genome,
        )?;
        let mut subtasks = subtasks.clone();
        subtasks.nets.iter_mut().for_each(Network::reset);
        let motor = [vec![0.0; d.outputs], vec![0.0; d.outputs]];
        Ok(Network {
            layout,
            hw_t: Vec::new(),
            hb: Vec::new(),
            ow_t: Vec::new(),
            ob: Vec::new(),
            hidden: Vec::new(),
            rec: Vec::new(),
            rate: Vec::new(),
            state: Vec::new(),
            unit_out: Vec::new(),
            fma: arbitrator.fma,
            arbitration: Some(Box::new(Arbitration {
                arbitrator,
                subtasks,
                motor,
                choice: 0,
            })),
        })
    }

    /// Sets the recurrent state back to zero (as after [`Network::new`]); nothing to do for
    /// `ffnn`. An arbitrated controller resets its subtask networks.
    pub fn reset(&mut self) {
        self.state.iter_mut().for_each(|s| *s = 0.0);
        if self.layout.kind == Kind::Ctrnn {
            self.unit_out = ctrnn_outputs(&self.state, &self.hb);
        }
        if let Some(a) = &mut self.arbitration {
            a.subtasks.nets.iter_mut().for_each(Network::reset);
            a.choice = 0;
        }
    }

    /// The subtask an `arbitrated` controller chose in its last step (0 = dropper,
    /// 1 = collector; 0 before the first step); `None` for other kinds.
    pub fn choice(&self) -> Option<usize> {
        self.arbitration.as_ref().map(|a| a.choice)
    }

    /// The layout.
    pub fn layout(&self) -> Layout {
        self.layout
    }

    /// Computes the outputs for `input` (length `inputs`) into `out` (length `outputs`;
    /// for `arbitrated`, the chosen subtask network's outputs).
    ///
    /// # Panics
    /// If the slice lengths do not match the layout.
    pub fn forward(&mut self, input: &[f64], out: &mut [f64]) {
        let Layout {
            inputs,
            hidden,
            outputs,
            kind,
        } = self.layout;
        match kind {
            Kind::Ffnn => {}
            Kind::Elman | Kind::Ctrnn => return self.forward_recurrent(input, out),
            Kind::Arbitrated => return self.forward_arbitrated(input, out),
        }
        assert_eq!(input.len(), inputs);
        assert_eq!(out.len(), outputs);
        if hidden == 8 && outputs == 2 {
            // The study's layout, with sizes known at compile time (same arithmetic).
            #[cfg(all(target_arch = "x86_64", target_os = "linux", target_env = "gnu"))]
            if self.fma {
                // SAFETY: the CPU has the features (`cpu::has_v3`).
                return unsafe { self.forward_fma(input, out) };
            }
            return self.forward_fixed::<8, 2, false>(input, out);
        }
        let acc = &mut self.hidden;
        acc.copy_from_slice(&self.hb);
        for (x, col) in input.iter().zip(self.hw_t.chunks_exact(hidden)) {
            for (a, w) in acc.iter_mut().zip(col) {
                *a += w * x;
            }
        }
        for a in acc.iter_mut() {
            *a = tanh(*a);
        }
        out.copy_from_slice(&self.ob);
        for (h, col) in acc.iter().zip(self.ow_t.chunks_exact(outputs)) {
            for (o, w) in out.iter_mut().zip(col) {
                *o += w * h;
            }
        }
        for o in out.iter_mut() {
            *o = tanh(*o);
        }
    }

    /// `elman` and `ctrnn`: the hidden layer with its recurrent state, then the output
    /// layer as `ffnn` (plain loops in genome order).
    fn forward_recurrent(&mut self, input: &[f64], out: &mut [f64]) {
        let Layout {
            inputs,
            hidden,
            outputs,
            kind,
        } = self.layout;
        assert_eq!(input.len(), inputs);
        assert_eq!(out.len(), outputs);
        // The input part W x, then the recurrent part.
        let acc = &mut self.hidden;
        match kind {
            Kind::Ctrnn => acc.iter_mut().for_each(|a| *a = 0.0),
            _ => acc.copy_from_slice(&self.hb),
        }
        for (x, col) in input.iter().zip(self.hw_t.chunks_exact(hidden)) {
            for (a, w) in acc.iter_mut().zip(col) {
                *a += w * x;
            }
        }
        match kind {
            Kind::Elman => {
                for (a, row) in acc.iter_mut().zip(self.rec.chunks_exact(hidden)) {
                    for (w, prev) in row.iter().zip(&self.state) {
                        *a += w * prev;
                    }
                }
                for a in acc.iter_mut() {
                    *a = tanh(*a);
                }
                self.state.copy_from_slice(acc);
            }
            Kind::Ctrnn => {
                // The recurrent term reads the units' outputs before the step, tanh(s + θ)
                // (`unit_out`); the step's new outputs become the next step's.
                for (h, a) in acc.iter_mut().enumerate() {
                    let row = &self.rec[h * hidden..(h + 1) * hidden];
                    let r: f64 = row.iter().zip(&self.unit_out).map(|(w, y)| w * y).sum();
                    let s = &mut self.state[h];
                    *s += (-*s + *a + r) * self.rate[h];
                    *a = tanh(*s + self.hb[h]);
                }
                self.unit_out.copy_from_slice(acc);
            }
            Kind::Ffnn | Kind::Arbitrated => unreachable!("forward runs these itself"),
        }
        out.copy_from_slice(&self.ob);
        for (h, col) in acc.iter().zip(self.ow_t.chunks_exact(outputs)) {
            for (o, w) in out.iter_mut().zip(col) {
                *o += w * h;
            }
        }
        for o in out.iter_mut() {
            *o = tanh(*o);
        }
    }

    /// `arbitrated`: the arbitrator's scores, every subtask network's outputs, then the
    /// chosen subtask's outputs into `out` (module docs).
    fn forward_arbitrated(&mut self, input: &[f64], out: &mut [f64]) {
        let a = self
            .arbitration
            .as_mut()
            .expect("an arbitrated network has its parts");
        assert_eq!(input.len(), self.layout.inputs);
        assert_eq!(out.len(), a.motor[0].len());
        let mut scores = [0.0; 2];
        a.arbitrator.forward(input, &mut scores);
        // The higher score wins; a tie (or NaN) chooses the dropper's network.
        a.choice = usize::from(scores[1] > scores[0]);
        // A subtask network with a state steps whether chosen or not (its state stays
        // current); a stateless one only when chosen (its outputs are all it has).
        for (k, (net, m)) in a
            .subtasks
            .nets
            .iter_mut()
            .zip(a.motor.iter_mut())
            .enumerate()
        {
            if k == a.choice || !net.state.is_empty() {
                net.forward(input, m);
            }
        }
        out.copy_from_slice(&a.motor[a.choice]);
    }

    cpu::v3_copy! {
        /// The study's layout compiled for x86-64-v3 (FMA and AVX2 among them): wider
        /// vectors for the sums (Rust never fuses a multiply and an add by itself, so the
        /// sums are the same) and the inline glibc `exp`. Everything `forward_fixed`
        /// reaches must be `#[inline(always)]` (the inline rule, `cpu`).
        ///
        /// # Safety
        /// The CPU must have the features (`cpu::has_v3`).
        #[cfg(all(target_os = "linux", target_env = "gnu"))]
        unsafe fn forward_fma(&mut self, input: &[f64], out: &mut [f64]) {
            self.forward_fixed::<8, 2, true>(input, out)
        }
    }

    /// `FMA`: use [`glibc_exp::tanh`] (only from [`Network::forward_fma`]).
    #[inline(always)]
    fn forward_fixed<const H: usize, const O: usize, const FMA: bool>(
        &mut self,
        input: &[f64],
        out: &mut [f64],
    ) {
        #[inline(always)]
        fn act<const FMA: bool>(x: f64) -> f64 {
            #[cfg(all(target_arch = "x86_64", target_os = "linux", target_env = "gnu"))]
            if FMA {
                // SAFETY: FMA is true only when called from `forward_fma`.
                return unsafe { glibc_exp::tanh(x) };
            }
            tanh(x)
        }
        let mut acc: [f64; H] = self.hb.as_slice().try_into().expect("H hidden biases");
        for (x, col) in input.iter().zip(self.hw_t.chunks_exact(H)) {
            let col: &[f64; H] = col.try_into().expect("H weights");
            for h in 0..H {
                acc[h] += col[h] * x;
            }
        }
        #[cfg(all(target_arch = "x86_64", target_os = "linux", target_env = "gnu"))]
        if FMA && H == 8 {
            // SAFETY: FMA is true only when called from `forward_fma` (AVX2 and FMA).
            unsafe {
                let lo = glibc_exp::tanh4([acc[0], acc[1], acc[2], acc[3]]);
                let hi = glibc_exp::tanh4([acc[4], acc[5], acc[6], acc[7]]);
                acc[..4].copy_from_slice(&lo);
                acc[4..].copy_from_slice(&hi);
            }
        } else {
            for a in acc.iter_mut() {
                *a = act::<FMA>(*a);
            }
        }
        #[cfg(not(all(target_arch = "x86_64", target_os = "linux", target_env = "gnu")))]
        for a in acc.iter_mut() {
            *a = act::<FMA>(*a);
        }
        let mut o: [f64; O] = self.ob.as_slice().try_into().expect("O output biases");
        for (&h, col) in acc.iter().zip(self.ow_t.chunks_exact(O)) {
            let col: &[f64; O] = col.try_into().expect("O weights");
            for k in 0..O {
                o[k] += col[k] * h;
            }
        }
        for (dst, v) in out.iter_mut().zip(o) {
            *dst = act::<FMA>(v);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_kind_is_named_as_the_configuration_spells_it() {
        // `controller.kind` in a configuration file and the name in messages agree.
        for kind in [Kind::Ffnn, Kind::Elman, Kind::Ctrnn, Kind::Arbitrated] {
            let spelled = serde_json::to_value(kind).unwrap();
            assert_eq!(spelled.as_str(), Some(kind.name()));
        }
    }

    #[test]
    fn spec_layout_has_194_genes() {
        assert_eq!(Layout::SPEC.genome_len(), 194);
    }

    #[test]
    fn forward_follows_the_documented_gene_order() {
        // 2 inputs, 2 hidden, 1 output: genes = [w00 w01 w10 w11 | b0 b1 | v0 v1 | c].
        let layout = Layout::ffnn(2, 2, 1);
        let g = Genome(vec![0.5, -1.0, 2.0, 0.0, 0.1, -0.2, 1.5, -0.5, 0.3]);
        let mut n = Network::new(layout, &g).unwrap();
        let mut out = [0.0];
        n.forward(&[1.0, 2.0], &mut out);
        let h0 = tanh(0.5 * 1.0 - 1.0 * 2.0 + 0.1f64);
        let h1 = tanh(2.0 * 1.0 + 0.0 * 2.0 - 0.2f64);
        let o = tanh(1.5 * h0 - 0.5 * h1 + 0.3f64);
        assert!((out[0] - o).abs() < 1e-15, "{} vs {o}", out[0]);
    }

    #[test]
    fn recurrent_kinds_by_hand() {
        // 1 input, 2 hidden, 1 output.
        // elman genes: [w0 w1 | r00 r01 r10 r11 | b0 b1 | v0 v1 | c].
        let layout = Layout {
            kind: Kind::Elman,
            ..Layout::ffnn(1, 2, 1)
        };
        assert_eq!(layout.genome_len(), 2 + 4 + 2 + 2 + 1);
        let g = Genome(vec![
            0.5, -1.0, 0.3, -0.2, 0.7, 0.1, 0.05, 0.2, 1.0, -1.5, 0.1,
        ]);
        let mut n = Network::new(layout, &g).unwrap();
        let mut out = [0.0];
        // Step 1: no context yet.
        n.forward(&[1.0], &mut out);
        let (h0, h1) = (tanh(0.5 + 0.05f64), tanh(-1.0 + 0.2f64));
        let o1 = tanh(1.0 * h0 - 1.5 * h1 + 0.1);
        assert!((out[0] - o1).abs() < 1e-15);
        // Step 2 reads step 1's hidden outputs.
        n.forward(&[-2.0], &mut out);
        let k0 = tanh(0.5 * -2.0 + 0.3 * h0 - 0.2 * h1 + 0.05);
        let k1 = tanh(-1.0 * -2.0 + 0.7 * h0 + 0.1 * h1 + 0.2);
        let o2 = tanh(1.0 * k0 - 1.5 * k1 + 0.1);
        assert!((out[0] - o2).abs() < 1e-15, "{} vs {o2}", out[0]);
        // A fresh network starts from zero context again, and so does a reset one.
        let mut fresh = Network::new(layout, &g).unwrap();
        fresh.forward(&[1.0], &mut out);
        assert!((out[0] - o1).abs() < 1e-15);
        n.reset();
        n.forward(&[1.0], &mut out);
        assert!((out[0] - o1).abs() < 1e-15);

        // ctrnn genes: [w0 w1 | r00 r01 r10 r11 | θ0 θ1 | g0 g1 | v0 v1 | c].
        let layout = Layout {
            kind: Kind::Ctrnn,
            ..Layout::ffnn(1, 2, 1)
        };
        assert_eq!(layout.genome_len(), 13);
        // g0 = 0 → τ0 = 10 control periods; g1 = −40 → tanh = −1, τ1 = 1.
        let g = Genome(vec![
            0.5, -1.0, 0.3, -0.2, 0.7, 0.1, 0.05, 0.2, 0.0, -40.0, 1.0, -1.5, 0.1,
        ]);
        let mut n = Network::new(layout, &g).unwrap();
        n.forward(&[1.0], &mut out);
        // s starts at 0: tanh(s + θ) = (tanh 0.05, tanh 0.2) before the step.
        let (y0, y1) = (tanh(0.05f64), tanh(0.2f64));
        let s0 = (0.5 + 0.3 * y0 - 0.2 * y1) / 10.0;
        let s1 = -1.0 + 0.7 * y0 + 0.1 * y1; // τ = 1: s jumps to its target
        let (h0, h1) = (tanh(s0 + 0.05), tanh(s1 + 0.2));
        let o1 = tanh(1.0 * h0 - 1.5 * h1 + 0.1);
        assert!((out[0] - o1).abs() < 1e-14, "{} vs {o1}", out[0]);
        n.forward(&[0.0], &mut out);
        let t0 = s0 + (-s0 + 0.3 * h0 - 0.2 * h1) / 10.0;
        let t1 = 0.7 * h0 + 0.1 * h1;
        let o2 = tanh(1.0 * tanh(t0 + 0.05) - 1.5 * tanh(t1 + 0.2) + 0.1);
        assert!((out[0] - o2).abs() < 1e-14, "{} vs {o2}", out[0]);
        // A reset network reads the zero state's outputs (tanh θ) again.
        n.reset();
        n.forward(&[1.0], &mut out);
        assert!(
            (out[0] - o1).abs() < 1e-14,
            "after reset: {} vs {o1}",
            out[0]
        );
    }

    /// Subtasks for the hand-computed arbitrated cases: 1 input, 2 motor outputs.
    fn hand_subtasks(dropper_kind: Kind) -> (Subtasks, Genome, Genome) {
        // dropper: [w | (r) | b | v0 v1 | c0 c1]; collector ffnn: w 2, b 0.5, v 0.5 0.5,
        // c 0.1 −0.1.
        let dl = Layout {
            kind: dropper_kind,
            ..Layout::ffnn(1, 1, 2)
        };
        let dg = match dropper_kind {
            Kind::Elman => Genome(vec![1.0, 0.8, 0.0, 1.0, -1.0, 0.0, 0.0]),
            _ => Genome(vec![1.0, 0.0, 1.0, -1.0, 0.0, 0.0]),
        };
        let cg = Genome(vec![2.0, 0.5, 0.5, 0.5, 0.1, -0.1]);
        let s = Subtasks::new(
            Network::new(dl, &dg).unwrap(),
            Network::new(Layout::ffnn(1, 1, 2), &cg).unwrap(),
        )
        .unwrap();
        (s, dg, cg)
    }

    #[test]
    fn arbitrated_forward_by_hand() {
        let (subtasks, _, _) = hand_subtasks(Kind::Ffnn);
        let layout = Layout {
            kind: Kind::Arbitrated,
            ..Layout::ffnn(1, 1, 2)
        };
        assert_eq!(layout.genome_len(), 6);
        // Arbitrator: hidden tanh(x), scores (tanh(−h), tanh(h)): x > 0 → collector.
        let ag = Genome(vec![1.0, 0.0, -1.0, 1.0, 0.0, 0.0]);
        assert_eq!(
            Network::new(layout, &ag).unwrap_err(),
            GenomeError::NoSubtasks
        );
        let mut n = Network::arbitrated(layout, &ag, &subtasks).unwrap();
        assert_eq!(n.choice(), Some(0));
        let mut out = [0.0; 2];
        n.forward(&[1.0], &mut out);
        let h = tanh(2.0 * 1.0 + 0.5f64);
        let want = [tanh(0.5 * h + 0.1), tanh(0.5 * h - 0.1)];
        assert_eq!(n.choice(), Some(1));
        assert!((out[0] - want[0]).abs() < 1e-15 && (out[1] - want[1]).abs() < 1e-15);
        n.forward(&[-0.5], &mut out);
        let h = tanh(-0.5f64);
        assert_eq!(n.choice(), Some(0));
        assert!((out[0] - tanh(h)).abs() < 1e-15 && (out[1] - tanh(-h)).abs() < 1e-15);
        // x = 0: both scores are 0, the tie chooses the dropper (outputs tanh 0 = 0).
        n.forward(&[0.0], &mut out);
        assert_eq!((n.choice(), out), (Some(0), [0.0, 0.0]));
        // The layout's genome length is checked, and a wrong kind is refused.
        assert!(Network::arbitrated(layout, &Genome(vec![0.0; 5]), &subtasks).is_err());
        assert!(Network::arbitrated(Layout::ffnn(1, 1, 2), &ag, &subtasks).is_err());
        // Through a Controller, and a wrong input count is refused.
        let c = Controller {
            layout,
            subtasks: Some(std::sync::Arc::new(subtasks.clone())),
        };
        let mut m = c.network(&ag).unwrap();
        m.forward(&[-0.5], &mut out);
        assert!((out[0] - tanh(h)).abs() < 1e-15);
        let wide = Layout {
            inputs: 2,
            ..layout
        };
        assert!(Network::arbitrated(wide, &Genome(vec![0.0; 9]), &subtasks).is_err());
    }

    #[test]
    fn arbitrated_subtasks_keep_their_state_when_not_chosen() {
        // An elman dropper runs in every step, chosen or not: in step 2 (chosen) its
        // output is that of the same network fed both steps' inputs alone.
        let (subtasks, dg, _) = hand_subtasks(Kind::Elman);
        let layout = Layout {
            kind: Kind::Arbitrated,
            ..Layout::ffnn(1, 1, 2)
        };
        let ag = Genome(vec![1.0, 0.0, -1.0, 1.0, 0.0, 0.0]);
        let mut n = Network::arbitrated(layout, &ag, &subtasks).unwrap();
        let mut alone = Network::new(
            Layout {
                kind: Kind::Elman,
                ..Layout::ffnn(1, 1, 2)
            },
            &dg,
        )
        .unwrap();
        let (mut out, mut want) = ([0.0; 2], [0.0; 2]);
        n.forward(&[1.0], &mut out);
        assert_eq!(n.choice(), Some(1));
        alone.forward(&[1.0], &mut want);
        n.forward(&[-1.0], &mut out);
        alone.forward(&[-1.0], &mut want);
        assert_eq!(n.choice(), Some(0));
        assert_eq!(out, want);
        // By hand: h1 = tanh 1, h2 = tanh(−1 + 0.8 h1), outputs (tanh h2, tanh −h2).
        let h2 = tanh(-1.0 + 0.8 * tanh(1.0f64));
        assert!((out[0] - tanh(h2)).abs() < 1e-15);
        // A reset starts the subtask networks again.
        n.reset();
        n.forward(&[-1.0], &mut out);
        assert!((out[0] - tanh(tanh(-1.0f64))).abs() < 1e-15);
        // Nested arbitration and mismatched subtasks are refused.
        let arb = Network::arbitrated(layout, &ag, &subtasks).unwrap();
        assert!(Subtasks::new(arb, alone.clone()).is_err());
        let other = Network::new(Layout::ffnn(2, 1, 2), &Genome(vec![0.0; 7])).unwrap();
        assert!(Subtasks::new(other, alone).is_err());
    }

    #[test]
    fn descriptions_name_their_layout() {
        for kind in [Kind::Ffnn, Kind::Elman, Kind::Ctrnn, Kind::Arbitrated] {
            for (i, h, o) in [(21, 8, 2), (3, 1, 1), (21, 16, 2)] {
                let l = Layout {
                    inputs: i,
                    hidden: h,
                    outputs: o,
                    kind,
                };
                assert_eq!(Layout::from_description(&l.describe()), Some(l));
            }
        }
        assert_eq!(
            Layout::from_description("21-8-2 tanh network, 195 genes: x"),
            None
        );
        assert_eq!(Layout::from_description("atta genome"), None);
        assert_eq!(Layout::from_description("21-8 tanh network, 1 genes"), None);
        assert!(Layout {
            kind: Kind::Arbitrated,
            ..Layout::SPEC
        }
        .describe()
        .starts_with("21-8-2 arbitrator network, 194 genes"));
    }

    #[test]
    fn layouts_describe_kind_and_shape() {
        let ff = Layout::SPEC.describe();
        assert!(
            ff.starts_with("21-8-2 tanh network, 194 genes: hidden weights"),
            "{ff}"
        );
        let el = Layout {
            kind: Kind::Elman,
            ..Layout::SPEC
        };
        assert_eq!(el.genome_len(), 258);
        assert!(el.describe().starts_with("21-8-2 elman network, 258 genes"));
        let ct = Layout {
            kind: Kind::Ctrnn,
            ..Layout::SPEC
        };
        assert_eq!(ct.genome_len(), 266);
        assert!(ct.describe().starts_with("21-8-2 ctrnn network, 266 genes"));
    }

    #[test]
    fn fast_tanh_matches_std_tanh() {
        let mut worst: f64 = 0.0;
        for i in -200_000..=200_000 {
            let x = i as f64 * 1e-4;
            worst = worst.max((tanh(x) - x.tanh()).abs());
        }
        assert!(worst < 4.5e-16, "max abs error {worst}");
        assert_eq!(tanh(1e6), 1.0);
        assert_eq!(tanh(-1e6), -1.0);
        assert_eq!(tanh(0.0), 0.0);
    }

    #[test]
    fn fixed_size_path_equals_the_general_loop() {
        let layout = Layout::SPEC;
        let g = Genome(
            (0..194)
                .map(|i| ((i * 37 % 101) as f64 - 50.0) / 60.0)
                .collect(),
        );
        let mut n = Network::new(layout, &g).unwrap();
        let x: Vec<f64> = (0..21).map(|i| (i as f64 * 0.13).sin()).collect();
        let mut fast = [0.0; 2];
        n.forward(&x, &mut fast);
        // Textbook loop in genome order.
        let mut h = [0.0; 8];
        for (k, hk) in h.iter_mut().enumerate() {
            let mut a = g.0[168 + k];
            for (j, xj) in x.iter().enumerate() {
                a += g.0[k * 21 + j] * xj;
            }
            *hk = tanh(a);
        }
        for (o, f) in fast.iter().enumerate() {
            let mut a = g.0[192 + o];
            for (k, hk) in h.iter().enumerate() {
                a += g.0[176 + o * 8 + k] * hk;
            }
            assert_eq!(f.to_bits(), tanh(a).to_bits());
        }
    }

    #[cfg(all(target_arch = "x86_64", target_os = "linux", target_env = "gnu"))]
    #[test]
    fn inline_exp_is_glibc_exp_bit_for_bit() {
        use rand::{RngExt, SeedableRng};
        // Where glibc runs its FMA variant (FMA and AVX2) the results are the same bits;
        // elsewhere glibc runs another variant and they may differ in the last bit.
        let same_bits = glibc_exp::available();
        let mut worst_ulps = 0u64;
        let mut check = |x: f64| {
            let (ours, libm) = (glibc_exp::exp_portable(x), x.exp());
            if same_bits {
                assert_eq!(ours.to_bits(), libm.to_bits(), "exp({x:e})");
            } else if ours != libm {
                worst_ulps = worst_ulps.max(ours.to_bits().abs_diff(libm.to_bits()));
            }
        };
        // Dense where the network lives (tanh of sums of weighted inputs: 2x in ±40) …
        for i in -400_000..=400_000 {
            check(i as f64 * 1e-4);
        }
        // … random over the whole inline range and beyond, and the special values.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for _ in 0..400_000 {
            let m: f64 = rng.random_range(-60.0..10.0);
            let sign = if rng.random::<bool>() { 1.0 } else { -1.0 };
            check(sign * 2f64.powf(m));
        }
        for x in [
            0.0, -0.0, 1e-300, 5e-324, 511.9, 512.0, -512.0, 709.78, 709.79, -745.1,
        ] {
            check(x);
        }
        for x in [f64::INFINITY, f64::NEG_INFINITY, f64::MAX, f64::MIN] {
            check(x);
        }
        assert!(worst_ulps <= 1, "{worst_ulps} ulps from libm");
        assert!(glibc_exp::exp_portable(f64::NAN).is_nan());
        if same_bits {
            for i in -100_000..=100_000 {
                let x = i as f64 * 3e-4;
                // SAFETY: available() holds.
                let ours = unsafe { glibc_exp::tanh(x) };
                assert_eq!(ours.to_bits(), tanh(x).to_bits(), "tanh({x})");
            }
        }
    }

    #[cfg(all(target_arch = "x86_64", target_os = "linux", target_env = "gnu"))]
    #[test]
    fn four_lane_tanh_is_the_scalar_tanh_bit_for_bit_and_the_network_uses_it() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        // Through the network (every CPU): hidden units as the scalar activation makes them.
        let act = |a: f64| {
            if cpu::has_v3() {
                // SAFETY: the CPU has the features.
                unsafe { glibc_exp::tanh(a) }
            } else {
                tanh(a)
            }
        };
        for _ in 0..2_000 {
            let g = Genome((0..194).map(|_| rng.random_range(-3.0..3.0)).collect());
            let x: Vec<f64> = (0..21).map(|_| rng.random_range(-1.0..1.0)).collect();
            let mut n = Network::new(Layout::SPEC, &g).unwrap();
            let mut out = [0.0; 2];
            n.forward(&x, &mut out);
            let h: Vec<f64> = (0..8)
                .map(|k| act((0..21).fold(g.0[168 + k], |a, j| a + g.0[k * 21 + j] * x[j])))
                .collect();
            for (o, f) in out.iter().enumerate() {
                let a = (0..8).fold(g.0[192 + o], |a, k| a + g.0[176 + o * 8 + k] * h[k]);
                assert_eq!(f.to_bits(), act(a).to_bits());
            }
        }
        // Directly: this compares the four lanes with the scalar code, so it needs the CPU.
        cpu::require_v3("four_lane_tanh_is_the_scalar_tanh_bit_for_bit");
        let check = |x: [f64; 4]| {
            // SAFETY: available() holds.
            let (four, one) = unsafe { (glibc_exp::tanh4(x), x.map(|v| glibc_exp::tanh(v))) };
            assert_eq!(four.map(f64::to_bits), one.map(f64::to_bits), "{x:?}");
        };
        for _ in 0..200_000 {
            check(std::array::from_fn(|_| rng.random_range(-20.0..20.0)));
        }
        // Lanes outside the inline range (tiny, huge, zero, NaN) next to ordinary ones.
        for odd in [
            0.0,
            -0.0,
            1e-300,
            3e-17,
            300.0,
            -1e6,
            f64::NAN,
            f64::INFINITY,
        ] {
            for lane in 0..4 {
                let mut x = [0.3, -1.7, 2.5, -0.01];
                x[lane] = odd;
                check(x);
            }
        }
    }

    #[test]
    fn wrong_length_is_refused() {
        let e = Network::new(Layout::SPEC, &Genome(vec![0.0; 193])).unwrap_err();
        assert_eq!(
            e,
            GenomeError::WrongLength {
                expected: 194,
                found: 193
            }
        );
    }
}
