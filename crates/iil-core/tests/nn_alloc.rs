//! The hot path does not allocate: forward, backward, fit_batch with Adam and SGD, and the
//! inference pass of TIPS' encoder, after a warm-up call with the largest batch. A counting global allocator tracks this thread's
//! allocations and live blocks.
//!
//! The one exception is not ours: nalgebra hands products with every dimension above 5 to
//! matrixmultiply, which allocates one packing buffer per product and frees it before
//! returning. So a step with large products (the CNN's) may allocate, but at most one block is
//! live at any time and nothing is retained; the policy MLPs' products are small and their
//! steps (the D-COACH feedback step on 4-16-16-2) allocate nothing at all.

use iil_core::nn::{
    Activation, Adam, CnnConfig, ConvSpec, InferenceBuffers, Init, MlpConfig, Network, Sgd,
    fit_batch,
};
use rand::SeedableRng;
use rand_pcg::Pcg64;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
    static LIVE: Cell<isize> = const { Cell::new(0) };
    static PEAK: Cell<isize> = const { Cell::new(0) };
}

fn allocated() {
    ALLOCATIONS.with(|n| n.set(n.get() + 1));
    let live = LIVE.with(|l| {
        l.set(l.get() + 1);
        l.get()
    });
    PEAK.with(|p| p.set(p.get().max(live)));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        allocated();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.with(|l| l.set(l.get() - 1));
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// What `f` did to the heap.
#[derive(Debug)]
struct HeapUse {
    allocations: usize,
    /// Blocks still live after `f` that were not before.
    retained: isize,
    /// Most blocks live at once beyond those live before.
    peak_extra: isize,
}

fn heap_use(f: impl FnOnce()) -> HeapUse {
    let (count, live) = (ALLOCATIONS.with(Cell::get), LIVE.with(Cell::get));
    PEAK.with(|p| p.set(live));
    f();
    HeapUse {
        allocations: ALLOCATIONS.with(Cell::get) - count,
        retained: LIVE.with(Cell::get) - live,
        peak_extra: PEAK.with(Cell::get) - live,
    }
}

fn networks() -> Vec<Network> {
    let mlp = MlpConfig {
        input: 4,
        hidden: vec![16, 16],
        output: 2,
        activation: Activation::leaky_relu(),
        output_activation: Activation::Tanh,
        init: Init::Glorot,
    };
    let cnn = CnnConfig {
        height: 20,
        width: 20,
        channels: 3,
        convs: vec![
            ConvSpec {
                out_channels: 4,
                kernel: 4,
                stride: 2,
                padding: 1,
            },
            ConvSpec {
                out_channels: 8,
                kernel: 3,
                stride: 1,
                padding: 0,
            },
        ],
        coord_channels: false,
        keypoints: false,
        hidden: vec![16],
        output: 6,
        activation: Activation::leaky_relu(),
        output_activation: Activation::Tanh,
        init: Init::He,
    };
    let mut rng = Pcg64::seed_from_u64(0);
    vec![Network::mlp(&mlp, &mut rng), Network::cnn(&cnn, &mut rng)]
}

#[test]
fn steps_after_warm_up_retain_nothing_and_hold_at_most_one_transient_block() {
    for mut net in networks() {
        let x = vec![0.3f32; 32 * net.input_len()];
        let y = vec![0.1f32; 32 * net.output_len()];
        let grad = vec![1.0f32; 32 * net.output_len()];
        let (one_x, one_y) = (&x[..net.input_len()], &y[..net.output_len()]);
        let mut adam = Adam::new(1e-3, 0.9, 0.999, 1e-8);
        let mut sgd = Sgd { lr: 1e-3 };
        // Warm-up: buffers grow to batch 32, Adam creates its moments.
        fit_batch(&mut net, &mut adam, &x, &y, 32);
        net.forward(&x, 32);
        net.backward(&grad);

        let used = heap_use(|| {
            for _ in 0..5 {
                // The D-COACH feedback step: 1 immediate update + 1 batch update.
                fit_batch(&mut net, &mut adam, one_x, one_y, 1);
                fit_batch(&mut net, &mut adam, &x, &y, 32);
                fit_batch(&mut net, &mut sgd, &x, &y, 32);
                net.forward(one_x, 1);
                net.forward(&x, 32);
                net.backward(&grad);
            }
        });
        assert_eq!(used.retained, 0, "{used:?} for {net:?}");
        assert!(used.peak_extra <= 1, "{used:?} for {net:?}");
    }
}

#[test]
fn mlp_steps_do_not_allocate_at_all() {
    let mut net = networks().remove(0);
    let (x, y) = (vec![0.3f32; 32 * 4], vec![0.1f32; 32 * 2]);
    let mut adam = Adam::new(1e-3, 0.9, 0.999, 1e-8);
    fit_batch(&mut net, &mut adam, &x, &y, 32);
    net.backward(&y);
    let used = heap_use(|| {
        for _ in 0..10 {
            net.forward(&x[..4], 1);
            net.backward(&y[..2]);
            fit_batch(&mut net, &mut adam, &x[..4], &y[..2], 1);
            fit_batch(&mut net, &mut adam, &x, &y, 32);
        }
    });
    assert_eq!(used.allocations, 0, "{used:?}");
}

#[test]
fn the_inference_pass_does_not_allocate_after_warm_up() {
    let config = MlpConfig {
        input: 10,
        hidden: vec![64, 64],
        output: 8,
        activation: Activation::leaky_relu(),
        output_activation: Activation::Identity,
        init: Init::Glorot,
    };
    let mut net = Network::mlp(&config, &mut Pcg64::seed_from_u64(0));
    let (state, actions) = (vec![0.3f32; 8], vec![0.1f32; 500 * 2]);
    let mut buffers = InferenceBuffers::default();
    net.infer_shared(
        &state,
        &actions,
        500,
        &[0, 1, 2, 3, 4, 5, 6, 7],
        &mut buffers,
    );
    let used = heap_use(|| {
        for batch in [500, 1, 37, 500] {
            let rest = &actions[..batch * 2];
            std::hint::black_box(net.infer_shared(&state, rest, batch, &[3, 5], &mut buffers));
        }
    });
    assert_eq!(used.allocations, 0, "{used:?}");
}

#[test]
fn the_counter_sees_allocations() {
    let used = heap_use(|| {
        let kept = std::hint::black_box(vec![1u8; 10]);
        std::mem::forget(kept);
        drop(std::hint::black_box(vec![1u8; 10]));
    });
    assert_eq!(
        (used.allocations, used.retained, used.peak_extra),
        (2, 1, 2)
    );
}
