//! The controller: a fully connected feed-forward network with one hidden layer, tanh on
//! hidden and output units, with biases (docs/model.md).
//!
//! Genome order: hidden weights row by row (`hidden × inputs`, row h holds the weights
//! into hidden unit h), hidden biases (`hidden`), output weights row by row
//! (`outputs × hidden`), output biases (`outputs`). For 21-8-2 that is
//! 168 + 8 + 16 + 2 = 194 genes.

use crate::genome::{Genome, GenomeError};

/// Sizes of the network's layers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Layout {
    /// Input units.
    pub inputs: usize,
    /// Hidden units.
    pub hidden: usize,
    /// Output units.
    pub outputs: usize,
}

impl Layout {
    /// The study's controller: 21 → 8 → 2.
    pub const SPEC: Layout = Layout {
        inputs: 21,
        hidden: 8,
        outputs: 2,
    };

    /// Genome length for this layout.
    pub fn genome_len(&self) -> usize {
        self.hidden * self.inputs + self.hidden + self.outputs * self.hidden + self.outputs
    }

    /// One-line description of the gene order, for file headers and manifests.
    pub fn describe(&self) -> String {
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

/// tanh(x) = 1 − 2 / (e^{2x} + 1): one `exp` instead of libm's `expm1`-based `tanh`,
/// about twice as fast; absolute error below 4.5e-16 (tested), saturating exactly at ±1.
#[inline]
pub fn tanh(x: f64) -> f64 {
    1.0 - 2.0 / ((2.0 * x).exp() + 1.0)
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
}

impl Network {
    /// A network with `genome`'s weights; fails if the length does not match `layout`.
    pub fn new(layout: Layout, genome: &Genome) -> Result<Network, GenomeError> {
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
        } = layout;
        let (hw, rest) = genome.0.split_at(hidden * inputs);
        let (hb, rest) = rest.split_at(hidden);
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
        })
    }

    /// The layout.
    pub fn layout(&self) -> Layout {
        self.layout
    }

    /// Computes the outputs for `input` (length `inputs`) into `out` (length `outputs`).
    ///
    /// # Panics
    /// If the slice lengths do not match the layout.
    pub fn forward(&mut self, input: &[f64], out: &mut [f64]) {
        let Layout {
            inputs,
            hidden,
            outputs,
        } = self.layout;
        assert_eq!(input.len(), inputs);
        assert_eq!(out.len(), outputs);
        if hidden == 8 && outputs == 2 {
            // The study's layout, with sizes known at compile time (same arithmetic).
            return self.forward_fixed::<8, 2>(input, out);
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

    fn forward_fixed<const H: usize, const O: usize>(&mut self, input: &[f64], out: &mut [f64]) {
        let mut acc: [f64; H] = self.hb.as_slice().try_into().expect("H hidden biases");
        for (x, col) in input.iter().zip(self.hw_t.chunks_exact(H)) {
            let col: &[f64; H] = col.try_into().expect("H weights");
            for h in 0..H {
                acc[h] += col[h] * x;
            }
        }
        let mut o: [f64; O] = self.ob.as_slice().try_into().expect("O output biases");
        for (a, col) in acc.iter().zip(self.ow_t.chunks_exact(O)) {
            let h = tanh(*a);
            let col: &[f64; O] = col.try_into().expect("O weights");
            for k in 0..O {
                o[k] += col[k] * h;
            }
        }
        for (dst, v) in out.iter_mut().zip(o) {
            *dst = tanh(v);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spec_layout_has_194_genes() {
        assert_eq!(Layout::SPEC.genome_len(), 194);
    }

    #[test]
    fn forward_follows_the_documented_gene_order() {
        // 2 inputs, 2 hidden, 1 output: genes = [w00 w01 w10 w11 | b0 b1 | v0 v1 | c].
        let layout = Layout {
            inputs: 2,
            hidden: 2,
            outputs: 1,
        };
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
