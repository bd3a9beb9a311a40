//! The controller: a fully connected feed-forward network with one hidden layer, tanh on
//! hidden and output units, with biases (SPEC §4).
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
    /// The SPEC controller: 21 → 8 → 2.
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

/// A network ready to run, with its weights laid out as in the genome.
#[derive(Clone, Debug)]
pub struct Network {
    layout: Layout,
    w: Vec<f64>,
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
        Ok(Network {
            layout,
            w: genome.0.clone(),
            hidden: vec![0.0; layout.hidden],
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
        let (hw, rest) = self.w.split_at(hidden * inputs);
        let (hb, rest) = rest.split_at(hidden);
        let (ow, ob) = rest.split_at(outputs * hidden);
        for (h, (row, b)) in self.hidden.iter_mut().zip(hw.chunks_exact(inputs).zip(hb)) {
            let mut acc = *b;
            for (w, x) in row.iter().zip(input) {
                acc += w * x;
            }
            *h = acc.tanh();
        }
        for (o, (row, b)) in out.iter_mut().zip(ow.chunks_exact(hidden).zip(ob)) {
            let mut acc = *b;
            for (w, x) in row.iter().zip(&self.hidden) {
                acc += w * x;
            }
            *o = acc.tanh();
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
        let h0 = (0.5 * 1.0 - 1.0 * 2.0 + 0.1f64).tanh();
        let h1 = (2.0 * 1.0 + 0.0 * 2.0 - 0.2f64).tanh();
        let o = (1.5 * h0 - 0.5 * h1 + 0.3f64).tanh();
        assert!((out[0] - o).abs() < 1e-15, "{} vs {o}", out[0]);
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
