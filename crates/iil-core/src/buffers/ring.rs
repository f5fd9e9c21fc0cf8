//! Fixed-capacity FIFO storage of equal-length f32 rows: the oldest row goes out first.

/// Rows of `width` f32 in a ring of `capacity` rows.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Ring {
    width: usize,
    capacity: usize,
    data: Vec<f32>,
    /// Index of the oldest row once the ring is full.
    start: usize,
    len: usize,
}

impl Ring {
    pub(crate) fn new(width: usize, capacity: usize) -> Self {
        Ring {
            width,
            capacity,
            data: Vec::new(),
            start: 0,
            len: 0,
        }
    }

    pub(crate) fn len(&self) -> usize {
        self.len
    }

    pub(crate) fn width(&self) -> usize {
        self.width
    }

    /// Appends a row, dropping the oldest when full. `row.len() == width`.
    pub(crate) fn push(&mut self, row: &[f32]) {
        debug_assert_eq!(row.len(), self.width);
        if self.len < self.capacity {
            self.data.extend_from_slice(row);
            self.len += 1;
        } else {
            let at = self.start * self.width;
            self.data[at..at + self.width].copy_from_slice(row);
            self.start = (self.start + 1) % self.capacity;
        }
    }

    /// The `i`-th row, oldest first.
    pub(crate) fn row(&self, i: usize) -> &[f32] {
        let at = ((self.start + i) % self.capacity) * self.width;
        &self.data[at..at + self.width]
    }

    /// All rows, oldest first, as one flat vector.
    pub(crate) fn to_flat(&self) -> Vec<f32> {
        (0..self.len)
            .flat_map(|i| self.row(i).iter().copied())
            .collect()
    }
}
