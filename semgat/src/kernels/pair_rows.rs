//! Rows of two halves side by side: a layer's projections `[P | Q]` (`y`, a node's own
//! projection, then its projection as a neighbour, `F'` each; and their gradients), and the
//! GAT's attention scores `[P a | Q a]` (`H` each). The views name the halves, so that no
//! kernel computes their offsets.

/// Rows of two halves of `half` values each, to read.
#[derive(Clone, Copy)]
pub(crate) struct PairRows<'a> {
    data: &'a [f32],
    half: usize,
}

impl<'a> PairRows<'a> {
    /// `data` as rows of two halves of `half` values.
    #[inline(always)]
    pub(crate) fn new(data: &'a [f32], half: usize) -> PairRows<'a> {
        PairRows { data, half }
    }

    /// Rows in the view.
    #[inline(always)]
    pub(crate) fn rows(&self) -> usize {
        self.data.len() / (2 * self.half).max(1)
    }

    /// Row `r`'s first half: the node's own (`P_r`).
    #[inline(always)]
    pub(crate) fn own(&self, r: usize) -> &'a [f32] {
        let start = 2 * self.half * r;
        &self.data[start..start + self.half]
    }

    /// Row `j`'s second half: the node as a neighbour (`Q_j`).
    #[inline(always)]
    pub(crate) fn neighbour(&self, j: usize) -> &'a [f32] {
        let start = (2 * j + 1) * self.half;
        &self.data[start..start + self.half]
    }
}

/// Rows of two halves of `half` values each, to write.
pub(crate) struct PairRowsMut<'a> {
    data: &'a mut [f32],
    half: usize,
}

impl<'a> PairRowsMut<'a> {
    /// `data` as rows of two halves of `half` values.
    #[inline(always)]
    pub(crate) fn new(data: &'a mut [f32], half: usize) -> PairRowsMut<'a> {
        PairRowsMut { data, half }
    }

    /// Row `r`'s first half.
    #[inline(always)]
    pub(crate) fn own(&mut self, r: usize) -> &mut [f32] {
        let start = 2 * self.half * r;
        &mut self.data[start..start + self.half]
    }

    /// Row `j`'s second half.
    #[inline(always)]
    pub(crate) fn neighbour(&mut self, j: usize) -> &mut [f32] {
        let start = (2 * j + 1) * self.half;
        &mut self.data[start..start + self.half]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_halves_are_where_the_layout_puts_them() {
        // Two rows of halves of 3: [0 1 2 | 3 4 5], [6 7 8 | 9 10 11].
        let data: Vec<f32> = (0..12).map(|v| v as f32).collect();
        let rows = PairRows::new(&data, 3);
        assert_eq!(rows.rows(), 2);
        assert_eq!(rows.own(1), &[6.0, 7.0, 8.0]);
        assert_eq!(rows.neighbour(0), &[3.0, 4.0, 5.0]);
        let mut data = data;
        let mut rows = PairRowsMut::new(&mut data, 3);
        rows.neighbour(1)[0] = -1.0;
        rows.own(0)[2] = -2.0;
        assert_eq!((data[9], data[2]), (-1.0, -2.0));
    }
}
