//! The replay memory of Algorithm 2: the last `capacity` samples, first in, first out; mini-batches
//! are drawn uniformly from it.

use zerodrive_core::Rng;

use crate::trainer::Sample;

/// A ring buffer of training samples.
#[derive(Clone, Debug, PartialEq)]
pub struct ReplayMemory {
    samples: Vec<Sample>,
    capacity: usize,
    /// Where the next sample goes once the memory is full.
    head: usize,
}

impl ReplayMemory {
    /// An empty memory holding at most `capacity` samples (at least one).
    pub fn new(capacity: usize) -> Self {
        Self {
            samples: Vec::new(),
            capacity: capacity.max(1),
            head: 0,
        }
    }

    /// Rebuilds a memory from its samples in storage order and its head (a checkpoint).
    pub fn from_parts(samples: Vec<Sample>, capacity: usize, head: usize) -> Self {
        let capacity = capacity.max(1);
        let head = if samples.len() < capacity {
            0
        } else {
            head % capacity
        };
        Self {
            samples,
            capacity,
            head,
        }
    }

    /// Adds a sample, replacing the oldest once full.
    pub fn push(&mut self, s: Sample) {
        if self.samples.len() < self.capacity {
            self.samples.push(s);
        } else {
            self.samples[self.head] = s;
            self.head = (self.head + 1) % self.capacity;
        }
    }

    /// Samples held.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// Nothing held yet.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// The samples in storage order (for checkpoints and calibration).
    pub fn samples(&self) -> &[Sample] {
        &self.samples
    }

    /// Where the next sample goes once full.
    pub fn head(&self) -> usize {
        self.head
    }

    /// `size` samples drawn uniformly with replacement.
    pub fn minibatch(&self, size: usize, rng: &mut Rng) -> Vec<Sample> {
        if self.samples.is_empty() {
            return Vec::new();
        }
        (0..size)
            .map(|_| self.samples[rng.below(self.samples.len() as u32) as usize])
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use zerodrive_core::network::Features;
    use zerodrive_core::scene::Scene;
    use zerodrive_core::{Case, Params};

    fn sample(value: f32) -> Sample {
        Sample {
            features: Features::of(&Scene::EMPTY, &Params::default(), Case::Exit),
            policy: [0.2; 5],
            value,
        }
    }

    #[test]
    fn keeps_the_newest_and_restores_from_parts() {
        let mut m = ReplayMemory::new(3);
        for v in 0..5 {
            m.push(sample(v as f32));
        }
        let mut values: Vec<f32> = m.samples().iter().map(|s| s.value).collect();
        values.sort_by(f32::total_cmp);
        assert_eq!(values, [2.0, 3.0, 4.0]);
        let r = ReplayMemory::from_parts(m.samples().to_vec(), 3, m.head());
        assert_eq!(r, m);
        let batch = m.minibatch(8, &mut Rng::from_seed(1));
        assert_eq!(batch.len(), 8);
        assert!(batch.iter().all(|s| s.value >= 2.0));
    }
}
