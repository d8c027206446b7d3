//! A graph layer's `[rows, 2w]` buffers as rows of two `w`-wide halves: the centre half and
//! the neighbour half (the projections `P | Q`, the GAT's scores `sp | sq`, and their
//! gradients). Row `i` of the layer reads its own centre half and the neighbour halves of
//! its neighbours `j`.

/// Rows of a centre half and a neighbour half, to read.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Halves<'a> {
    data: &'a [f32],
    width: usize,
}

impl<'a> Halves<'a> {
    /// `data` (`[rows, 2 width]`) as rows of two `width`-wide halves.
    #[inline(always)]
    pub(crate) fn new(data: &'a [f32], width: usize) -> Self {
        Halves { data, width }
    }

    /// The centre half of row `r` (`P_r`, `sp_r`).
    #[inline(always)]
    pub(crate) fn centre(&self, r: usize) -> &'a [f32] {
        let start = 2 * self.width * r;
        &self.data[start..start + self.width]
    }

    /// The neighbour half of row `j` (`Q_j`, `sq_j`).
    #[inline(always)]
    pub(crate) fn neighbour(&self, j: usize) -> &'a [f32] {
        let start = 2 * self.width * j + self.width;
        &self.data[start..start + self.width]
    }
}

/// Rows of a centre half and a neighbour half, to write.
#[derive(Debug)]
pub(crate) struct HalvesMut<'a> {
    data: &'a mut [f32],
    width: usize,
}

impl<'a> HalvesMut<'a> {
    /// `data` (`[rows, 2 width]`) as rows of two `width`-wide halves.
    #[inline(always)]
    pub(crate) fn new(data: &'a mut [f32], width: usize) -> Self {
        HalvesMut { data, width }
    }

    /// The centre half of row `r`.
    #[inline(always)]
    pub(crate) fn centre(&mut self, r: usize) -> &mut [f32] {
        let start = 2 * self.width * r;
        &mut self.data[start..start + self.width]
    }

    /// The neighbour half of row `j`.
    #[inline(always)]
    pub(crate) fn neighbour(&mut self, j: usize) -> &mut [f32] {
        let start = 2 * self.width * j + self.width;
        &mut self.data[start..start + self.width]
    }
}
