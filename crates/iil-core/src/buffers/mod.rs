//! The buffers of the algorithms: `DemoBuffer` (state, label) and `ExperienceBuffer`
//! (s, a, s'), both FIFO with a capacity, and their seeded minibatch sampling.

mod demo;
mod experience;
mod ring;
mod sampling;

pub use demo::DemoBuffer;
pub use experience::ExperienceBuffer;
pub use sampling::sample_indices;
