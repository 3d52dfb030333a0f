//! Buffers for basis and output images, backed by transparent huge pages where the OS offers
//! them.
//!
//! A relight streams every basis byte once; with 4 KiB pages a 300 MB basis spans 77 000 pages
//! and every one is a TLB miss and a restart of the hardware prefetcher. On Linux with THP in
//! `madvise` mode (the common default), asking for huge pages on the buffer before it is first
//! touched makes it 2 MiB pages: `cargo bench --bench relight` measured a read-only pass over a
//! 1024² × 25 basis at 23 GB/s on 4 KiB pages and 33 GB/s on huge pages, on this machine.
//! Elsewhere (or when THP is off) the advice is a no-op and the buffer is an ordinary `Vec`.

/// Huge-page size the advice is aligned to (x86-64 and aarch64 with 4 KiB base pages).
const HUGE_PAGE: usize = 2 << 20;

/// A vector of `len` zeros, its memory advised for huge pages before the zeros are written.
#[must_use]
pub fn zeroed<T: Copy + Default>(len: usize) -> Vec<T> {
    let mut v = with_capacity(len);
    v.resize(len, T::default());
    v
}

/// A vector of `len` zero floats whose pages are not yet touched: the system maps them in,
/// zeroed and advised for huge pages, where each is first written. So a buffer that parallel
/// workers fill is faulted in by those workers, not by one thread writing zeros first.
#[must_use]
pub fn untouched_zeros(len: usize) -> Vec<f32> {
    // `vec!` of zeros allocates zeroed memory (`calloc`), which for a large buffer is fresh
    // pages from the system, not written here.
    let mut v = vec![0.0f32; len];
    advise_huge_pages(v.as_mut_ptr() as usize, len * std::mem::size_of::<f32>());
    v
}

/// A vector of `f(i)` for `i` in `0..len`, in huge pages (see [`zeroed`]).
#[must_use]
pub fn from_fn<T: Copy + Default>(len: usize, f: impl Fn(usize) -> T) -> Vec<T> {
    let mut v = with_capacity(len);
    v.extend((0..len).map(f));
    v
}

/// An empty vector with room for `len` values, that memory advised for huge pages before
/// anything is written to it: filled by the caller (its pages are touched as it fills them).
#[must_use]
pub fn with_capacity<T: Copy>(len: usize) -> Vec<T> {
    let mut v = Vec::with_capacity(len);
    advise_huge_pages(v.as_mut_ptr() as usize, len * std::mem::size_of::<T>());
    v
}

/// Advises the whole huge pages inside `[start, start + bytes)` for THP; below one huge page,
/// or off Linux, does nothing. Failure is harmless (the pages stay small), so it is ignored.
fn advise_huge_pages(start: usize, bytes: usize) {
    let first = start.next_multiple_of(HUGE_PAGE);
    let end = (start + bytes) / HUGE_PAGE * HUGE_PAGE;
    if end <= first {
        return;
    }
    madvise_huge(first, end - first);
}

#[cfg(target_os = "linux")]
fn madvise_huge(start: usize, bytes: usize) {
    // SAFETY: the caller passes whole huge pages inside the allocation its Vec just reserved;
    // MADV_HUGEPAGE changes no contents and no mapping, only how later faults are served.
    unsafe {
        libc::madvise(start as *mut libc::c_void, bytes, libc::MADV_HUGEPAGE);
    }
}

#[cfg(not(target_os = "linux"))]
fn madvise_huge(_start: usize, _bytes: usize) {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buffers_hold_what_was_asked_for() {
        let v: Vec<f32> = zeroed(3 << 20);
        assert_eq!(v.len(), 3 << 20);
        assert!(v.iter().all(|x| *x == 0.0));
        let w = from_fn(5 << 19, |i| i as u32);
        assert!(w.iter().enumerate().all(|(i, x)| *x == i as u32));
        // Below one huge page, and empty: plain vectors.
        assert_eq!(zeroed::<f32>(10), vec![0.0; 10]);
        let u = untouched_zeros(5 << 20);
        assert_eq!(u.len(), 5 << 20);
        assert!(u.iter().all(|x| x.to_bits() == 0));
        assert!(zeroed::<u8>(0).is_empty());
    }
}
