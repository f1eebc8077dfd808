#pragma once
// An allocator for the big arrays a BVH build writes once (its items, nodes and leaf blocks): blocks of a
// megabyte or more are aligned to 2 MB and advised to the kernel as transparent huge pages (Linux's
// MADV_HUGEPAGE, which the default "madvise" mode of transparent_hugepage waits for), so that filling them
// takes one page fault per 2 MB instead of one per 4 KB. Embree's builders advise their allocations the same
// way. Measured: building the wide BVH of a million spheres took 131,000 page faults and about a third of
// its CPU time in the kernel. Smaller blocks come from operator new as with std::allocator. Where the
// kernel has no huge pages the advice is ignored and the memory is ordinary.

#include <cstddef>
#include <cstdlib>
#include <new>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace glint {

template <class T>
struct HugePageAllocator {
    using value_type = T;
    static constexpr size_t huge_page = size_t{2} << 20;
    static constexpr size_t threshold = size_t{1} << 20;
    static constexpr bool over_aligned = alignof(T) > __STDCPP_DEFAULT_NEW_ALIGNMENT__;

    HugePageAllocator() = default;
    template <class U>
    HugePageAllocator(const HugePageAllocator<U>&) noexcept {}

    T* allocate(size_t n) {
        if (n > static_cast<size_t>(-1) / sizeof(T)) throw std::bad_array_new_length();
        size_t bytes = n * sizeof(T);
        if (bytes < threshold) {
            if constexpr (over_aligned) return static_cast<T*>(::operator new(bytes, std::align_val_t{alignof(T)}));
            return static_cast<T*>(::operator new(bytes));
        }
        size_t rounded = (bytes + huge_page - 1) / huge_page * huge_page;
        void* p = std::aligned_alloc(huge_page, rounded);
        if (!p) throw std::bad_alloc();
#if defined(__linux__) && defined(MADV_HUGEPAGE)
        madvise(p, rounded, MADV_HUGEPAGE);  // advice: a failure leaves ordinary pages
#endif
        return static_cast<T*>(p);
    }
    void deallocate(T* p, size_t n) noexcept {
        if (n * sizeof(T) >= threshold)
            std::free(p);
        else if constexpr (over_aligned)
            ::operator delete(p, std::align_val_t{alignof(T)});
        else
            ::operator delete(p);
    }
    template <class U>
    bool operator==(const HugePageAllocator<U>&) const noexcept { return true; }
};

/// A vector whose big buffers are backed by huge pages (HugePageAllocator).
template <class T>
using HugePageVector = std::vector<T, HugePageAllocator<T>>;

}  // namespace glint
