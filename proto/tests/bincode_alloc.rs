//! A lying bincode length prefix must not make the decoder allocate what it claims.
//!
//! This binary counts allocations with a global allocator, so it holds one test only (other
//! tests running beside it would be counted too).

#![allow(clippy::unwrap_used)]
// tests may unwrap

// A counting allocator needs `unsafe impl GlobalAlloc`; it only forwards to the system one.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use neurosym_proto::{Codec, DecodeError, DecodeLimits, Snapshot, StampedPoint};

struct Counting;

static LARGEST: AtomicUsize = AtomicUsize::new(0);

// SAFETY: every call forwards to `System` with the same arguments.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LARGEST.fetch_max(layout.size(), Ordering::Relaxed);
        // SAFETY: same layout, forwarded.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        LARGEST.fetch_max(layout.size(), Ordering::Relaxed);
        // SAFETY: same layout, forwarded.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        LARGEST.fetch_max(new_size, Ordering::Relaxed);
        // SAFETY: `ptr` came from `System` with this layout.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// bincode varint of 2^40: marker 253, then 8 bytes little endian.
fn claim_2_pow_40() -> Vec<u8> {
    let mut out = vec![253];
    out.extend_from_slice(&(1u64 << 40).to_le_bytes());
    out
}

#[test]
fn lying_length_prefixes_allocate_little_and_fail_fast() {
    let limits = DecodeLimits::default();
    // A Vec<StampedPoint> of 2^40 elements (24 TiB), in 10 bytes.
    let mut vec_payload = claim_2_pow_40();
    vec_payload.push(0);
    // A Snapshot whose request_id string claims 2^40 bytes, in 10 bytes.
    let mut string_payload = vec![1];
    string_payload.extend(claim_2_pow_40());
    assert_eq!((vec_payload.len(), string_payload.len()), (10, 10));

    LARGEST.store(0, Ordering::Relaxed);
    let start = Instant::now();
    let vec_err = Codec::Bincode
        .decode_unversioned::<Vec<StampedPoint>>(&vec_payload, &limits)
        .unwrap_err();
    let string_err = Codec::Bincode
        .decode::<Snapshot>(&string_payload, &limits)
        .unwrap_err();
    let elapsed = start.elapsed();
    let largest = LARGEST.load(Ordering::Relaxed);

    assert!(matches!(vec_err, DecodeError::Bincode(_)), "{vec_err:?}");
    assert!(
        matches!(string_err, DecodeError::Bincode(_)),
        "{string_err:?}"
    );
    // serde caps a sequence's preallocation at 1 MiB; the string is refused before any
    // allocation by bincode's claim limit.
    assert!(largest <= 1 << 20, "largest allocation {largest} bytes");
    assert!(elapsed < Duration::from_secs(1), "{elapsed:?}");
}
