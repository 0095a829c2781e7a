//! Integer delay line: a power-of-two ring buffer indexed with a mask.

/// A ring buffer of f64 samples. `read(0)` is the most recent push.
#[derive(Debug, Clone, Default)]
pub struct DelayLine {
    buf: Vec<f64>,
    mask: usize,
    /// Index of the most recent push.
    head: usize,
}

impl DelayLine {
    /// A line able to read delays up to `max_delay` samples.
    ///
    /// - Allocates: the buffer (next power of two above `max_delay`).
    pub fn new(max_delay: usize) -> Self {
        let len = (max_delay + 2).next_power_of_two();
        Self {
            buf: vec![0.0; len],
            mask: len - 1,
            head: 0,
        }
    }

    /// Largest delay `read` accepts.
    pub fn max_delay(&self) -> usize {
        self.mask
    }

    /// Push one sample.
    #[inline]
    pub fn push(&mut self, x: f64) {
        self.head = (self.head + 1) & self.mask;
        // SAFETY-free: the mask keeps the index in range.
        self.buf[self.head] = x;
    }

    /// Overwrite the sample pushed `delay` pushes ago (clamped like [`Self::read`]).
    #[inline]
    pub fn set(&mut self, delay: usize, x: f64) {
        let d = delay.min(self.mask);
        let i = self.head.wrapping_sub(d) & self.mask;
        self.buf[i] = x;
    }

    /// Overwrite the most recent sample.
    #[inline]
    pub fn pop_replace(&mut self, x: f64) {
        self.buf[self.head] = x;
    }

    /// The sample pushed `delay` pushes ago (`delay` ≤ [`Self::max_delay`]; clamped).
    #[inline]
    pub fn read(&self, delay: usize) -> f64 {
        let d = delay.min(self.mask);
        self.buf[(self.head.wrapping_sub(d)) & self.mask]
    }

    /// Zero the contents.
    pub fn reset(&mut self) {
        self.buf.fill(0.0);
    }

    /// Σ x² over the `len` most recent samples (energy bookkeeping in tests).
    pub fn sum_squares(&self, len: usize) -> f64 {
        (0..len.min(self.buf.len()))
            .map(|d| self.read(d).powi(2))
            .sum()
    }

    /// Flush denormal-range contents (per block).
    pub fn flush_denormals(&mut self) {
        for x in &mut self.buf {
            if x.abs() < 1e-30 {
                *x = 0.0;
            }
        }
    }

    /// [`Self::flush_denormals`] and [`Self::is_finite`] in one branch-free pass (the
    /// per-block housekeeping): true when every stored sample is finite.
    pub fn flush_denormals_and_check(&mut self) -> bool {
        let mut finite = true;
        for x in &mut self.buf {
            let v = *x;
            finite &= v.is_finite();
            *x = if v.abs() < 1e-30 { 0.0 } else { v };
        }
        finite
    }

    /// True when every stored sample is finite.
    pub fn is_finite(&self) -> bool {
        self.buf.iter().all(|x| x.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delays_by_index() {
        let mut d = DelayLine::new(5);
        for i in 0..20 {
            d.push(i as f64);
        }
        assert_eq!(d.read(0), 19.0);
        assert_eq!(d.read(5), 14.0);
    }
}
