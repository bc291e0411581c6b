// Counting of heap allocations for the allocation proofs (the counter lives in
// allocation_test.cpp, which replaces the global allocation functions).
#pragma once

#include <Eigen/Core>

namespace psocal::test {

/// Allocations made by the whole program so far.
long heap_allocations();

// Counts allocations over its lifetime, with Eigen's runtime check armed as well.
class HeapWatch {
 public:
  HeapWatch() : start_(heap_allocations()) { Eigen::internal::set_is_malloc_allowed(false); }
  ~HeapWatch() { Eigen::internal::set_is_malloc_allowed(true); }
  HeapWatch(const HeapWatch&) = delete;
  HeapWatch& operator=(const HeapWatch&) = delete;
  long allocations() const { return heap_allocations() - start_; }

 private:
  long start_;
};

// Ends the watch before asking: gtest's own reporting may allocate.
template <typename Work>
long allocations_during(Work&& work) {
  long count = 0;
  {
    HeapWatch watch;
    work();
    count = watch.allocations();
  }
  return count;
}

}  // namespace psocal::test
