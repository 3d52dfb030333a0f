//! The CPU features this build assumes. Inside the repository, cargo builds for the CPU that
//! builds (`-C target-cpu=native` in `.cargo/config.toml`): the compiler may then use AVX2,
//! FMA or AVX-512 anywhere, and such a binary copied to a CPU without them would die on its
//! first such instruction. [`check`] compares what the build assumes with what this CPU's
//! `cpuid` reports, so that the command line refuses to start with one clear line instead.
//!
//! The pixels do not depend on it: Rust never fuses a multiply and an add on its own, and the
//! vector kernels are chosen at run time either way, so a native build and a portable one
//! render the same bits (docs/performance.md, "A build for the CPU that builds").
//!
//! `is_x86_feature_detected!` cannot tell: it answers true, without asking the CPU, for every
//! feature the build was compiled with. Hence `cpuid` here, read as Intel's and AMD's manuals
//! give its bits, and the OS's register state (`xgetbv`) for the AVX and AVX-512 registers.
//!
//! Before Rust 1.89 the AVX-512 features were unstable, and stable `cfg(target_feature)` does
//! not report them even where `target-cpu` turns them on (rust-lang/rust#44839): a build with
//! such a toolchain checks the other features only.

/// One table of the features checked, from which [`NAMES`], [`assumed`] and `CPUID_BITS`
/// are made, so that their orders cannot drift apart: per feature, its name (as
/// `cfg(target_feature)` spells it), where `cpuid` reports it — the word (0: leaf 1 ECX,
/// 1: leaf 7 EBX, 2: leaf 0x8000_0001 ECX) and the bit — and the registers the OS must save
/// for it (0: none beyond XMM, 1: YMM, 2: YMM and the AVX-512 state).
macro_rules! features {
    ($($name:literal: $word:literal, $bit:literal, $state:literal;)*) => {
        /// The features checked, one bit each in this order.
        pub const NAMES: [&str; 18] = [$($name),*];

        /// The features of [`NAMES`] this build was compiled to assume, as bits.
        pub const fn assumed() -> u32 {
            let on = [$(cfg!(target_feature = $name)),*];
            let mut bits = 0;
            let mut i = 0;
            while i < on.len() {
                bits |= (on[i] as u32) << i;
                i += 1;
            }
            bits
        }

        /// Where `cpuid` reports each feature of [`NAMES`], in its order: the word, the bit
        /// as a mask, and the register state the OS must save.
        #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
        const CPUID_BITS: [(u8, u32, u8); 18] = [$(($word, 1 << $bit, $state)),*];
    };
}

features! {
    "sse3": 0, 0, 0;
    "ssse3": 0, 9, 0;
    "sse4.1": 0, 19, 0;
    "sse4.2": 0, 20, 0;
    "popcnt": 0, 23, 0;
    "avx": 0, 28, 1;
    "avx2": 1, 5, 1;
    "fma": 0, 12, 1;
    "bmi1": 1, 3, 0;
    "bmi2": 1, 8, 0;
    "lzcnt": 2, 5, 0; // AMD's ABM bit
    "f16c": 0, 29, 1;
    "movbe": 0, 22, 0;
    "avx512f": 1, 16, 2;
    "avx512cd": 1, 28, 2;
    "avx512bw": 1, 30, 2;
    "avx512dq": 1, 17, 2;
    "avx512vl": 1, 31, 2;
}

/// Bit i of a feature set: feature i of [`NAMES`]. A table, so that no shift by a variable
/// amount is needed (`shlx`, BMI2, is one of the very instructions checked for).
const FLAG: [u32; 18] = {
    let mut flags = [0; 18];
    let mut i = 0;
    while i < 18 {
        flags[i] = 1 << i;
        i += 1;
    }
    flags
};

/// The features of [`NAMES`] this CPU has and its OS keeps the registers of, as bits.
///
/// Built for the assumed features itself, this must not use them: the compiler vectorised an
/// earlier version with AVX-512 and shifted with BMI2's `shlx`, the very instructions a CPU
/// without them faults on. So no shift by a variable amount, and each step of the loop goes
/// through `black_box`, which keeps it scalar. (A build that assumes AVX itself encodes even
/// its SSE instructions as AVX: for such a build on a CPU without AVX the check can only hope
/// the compiler uses none here; `tools/cpu_check.sh` looks.)
#[cfg(target_arch = "x86_64")]
#[allow(unused_unsafe)] // `__cpuid_count` is unsafe at the MSRV, safe in newer Rust
pub fn present() -> u32 {
    use std::arch::x86_64::__cpuid_count;
    use std::hint::black_box;
    // SAFETY: `cpuid` exists on every x86-64 CPU; leaves past the maximum are not read.
    let (max, max_extended) =
        unsafe { (__cpuid_count(0, 0).eax, __cpuid_count(0x8000_0000, 0).eax) };
    let leaf1 = unsafe { __cpuid_count(1, 0) }.ecx;
    let leaf7 = if max >= 7 {
        unsafe { __cpuid_count(7, 0) }.ebx
    } else {
        0
    };
    let extended = if max_extended >= 0x8000_0001 {
        unsafe { __cpuid_count(0x8000_0001, 0) }.ecx
    } else {
        0
    };
    // The OS saves the XMM and YMM registers (XCR0 bits 1, 2) and the AVX-512 ones (5, 6, 7).
    let xcr0 = if leaf1 & 1 << 27 != 0 {
        // SAFETY: OSXSAVE (leaf 1, ECX bit 27) says `xgetbv` is enabled.
        unsafe { xgetbv0() }
    } else {
        0
    };
    let ymm = xcr0 & 0b110 == 0b110;
    let zmm = ymm && xcr0 & 0b1110_0000 == 0b1110_0000;
    let mut bits = 0;
    for i in 0..CPUID_BITS.len() {
        let (word, mask, state) = CPUID_BITS[black_box(i)];
        let word = match word {
            0 => leaf1,
            1 => leaf7,
            _ => extended,
        };
        let saved = match state {
            0 => true,
            1 => ymm,
            _ => zmm,
        };
        if word & mask != 0 && saved {
            bits = black_box(bits | FLAG[i]);
        }
    }
    bits
}

/// Elsewhere nothing of [`NAMES`] is assumed, so nothing needs to be present.
#[cfg(not(target_arch = "x86_64"))]
pub fn present() -> u32 {
    0
}

/// XCR0, the register state the OS saves.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "xsave")]
unsafe fn xgetbv0() -> u64 {
    std::arch::x86_64::_xgetbv(0)
}

/// The names of the features in `bits`, in [`NAMES`]' order.
pub fn names(bits: u32) -> impl Iterator<Item = &'static str> {
    NAMES
        .iter()
        .enumerate()
        .filter(move |(i, _)| bits & FLAG[*i] != 0)
        .map(|(_, n)| *n)
}

/// The features this build assumes that this CPU lacks, as bits (none on the CPU that built
/// it, and none for a portable build).
pub fn missing() -> u32 {
    // A constant: the shifts `assumed` makes are the compiler's, not the CPU's.
    const ASSUMED: u32 = assumed();
    ASSUMED & !present()
}

/// What is said before and after the missing features' names (comma-separated): one line.
pub const MESSAGE: [&str; 2] = [
    "error: this relight was built for a CPU with ",
    ", which this CPU lacks: build it on this machine (`cargo build --release`), or a portable one with RUSTFLAGS=\"-C target-cpu=x86-64-v3\" (AVX2) or RUSTFLAGS=\"-C target-cpu=x86-64\"\n",
];

/// Exits with [`MESSAGE`] on stderr if this CPU lacks a feature the build assumes. Only plain
/// integer work and calls into the (portable) standard library come before the test: code
/// built for the missing features must not run first.
#[inline(never)]
pub fn check() {
    let missing = missing();
    if missing != 0 {
        refuse(missing);
    }
}

#[cold]
#[inline(never)]
fn refuse(missing: u32) -> ! {
    use std::io::Write;
    let mut err = std::io::stderr().lock();
    let _ = err.write_all(MESSAGE[0].as_bytes());
    for (i, name) in names(missing).enumerate() {
        if i > 0 {
            let _ = err.write_all(b", ");
        }
        let _ = err.write_all(name.as_bytes());
    }
    let _ = err.write_all(MESSAGE[1].as_bytes());
    std::process::exit(1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_follow_their_bits_in_order() {
        assert_eq!(names(0).count(), 0);
        assert_eq!(names(1).collect::<Vec<_>>(), ["sse3"]);
        let avx512 = 1 << 13 | 1 << 15;
        assert_eq!(names(avx512).collect::<Vec<_>>(), ["avx512f", "avx512bw"]);
        assert_eq!(names(u32::MAX).count(), NAMES.len());
        assert!(!MESSAGE.concat().trim_end().contains('\n'));
    }

    /// The tests run on the machine that built them, which must have what the build assumes.
    #[test]
    fn the_cpu_that_built_the_tests_has_what_they_assume() {
        assert_eq!(names(missing()).collect::<Vec<_>>(), Vec::<&str>::new());
    }

    /// `cpuid` read by hand against the kernel's own reading of it, `/proc/cpuinfo`'s flags
    /// (Linux's names: `pni` for SSE3, `abm` for LZCNT, `sse4_1` for SSE4.1).
    #[cfg(all(target_arch = "x86_64", target_os = "linux"))]
    #[test]
    fn cpuid_agrees_with_the_kernels_flags() {
        let info = std::fs::read_to_string("/proc/cpuinfo").expect("/proc/cpuinfo");
        let flags: Vec<&str> = info
            .lines()
            .find_map(|l| l.strip_prefix("flags"))
            .expect("a flags line")
            .trim_start_matches([' ', '\t', ':'])
            .split_whitespace()
            .collect();
        let linux = |name: &'static str| match name {
            "sse3" => "pni",
            "sse4.1" => "sse4_1",
            "sse4.2" => "sse4_2",
            "lzcnt" => "abm",
            other => other,
        };
        let present = present();
        for (i, name) in NAMES.iter().enumerate() {
            let kernel = flags.contains(&linux(name));
            assert_eq!(present >> i & 1 == 1, kernel, "{name}");
        }
    }
}
