#pragma once
// A vector of trivially copyable values that keeps its first N on the stack: the analysis's
// bookkeeping (components, clusters, row orders) is a handful of indices for the plants' sizes,
// and a heap allocation for each list cost more than the work on it. Internal to src/.

#include <algorithm>
#include <cstddef>
#include <memory>
#include <type_traits>

namespace plantkit::detail {

template <class T, std::size_t N>
class SmallVector {
  static_assert(std::is_trivially_copyable_v<T> && std::is_trivially_destructible_v<T>);

 public:
  SmallVector() = default;
  explicit SmallVector(std::size_t n, const T& value = T()) { assign(n, value); }
  SmallVector(const SmallVector&) = delete;
  SmallVector& operator=(const SmallVector&) = delete;

  void assign(std::size_t n, const T& value) {
    size_ = 0;
    reserve(n);
    std::fill(data_, data_ + n, value);
    size_ = n;
  }
  void reserve(std::size_t n) {
    if (n <= capacity_) return;
    auto bigger = std::make_unique<T[]>(n);
    std::copy(data_, data_ + size_, bigger.get());
    heap_ = std::move(bigger);
    data_ = heap_.get();
    capacity_ = n;
  }
  void push_back(const T& v) {
    if (size_ == capacity_) reserve(2 * capacity_);
    data_[size_++] = v;
  }
  void pop_back() { --size_; }
  void clear() { size_ = 0; }

  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  T& operator[](std::size_t i) { return data_[i]; }
  const T& operator[](std::size_t i) const { return data_[i]; }
  T& back() { return data_[size_ - 1]; }
  T* begin() { return data_; }
  T* end() { return data_ + size_; }
  const T* begin() const { return data_; }
  const T* end() const { return data_ + size_; }

 private:
  alignas(16) T local_[N];  // 16: as Eigen aligns a MatrixXd's storage
  std::unique_ptr<T[]> heap_;
  T* data_ = local_;
  std::size_t size_ = 0, capacity_ = N;
};

/// k rounded up to even: the size of a block of doubles within a work array that keeps the next
/// block aligned to 16 bytes, as Eigen aligns a MatrixXd's storage.
constexpr std::ptrdiff_t aligned_size(std::ptrdiff_t k) { return (k + 1) / 2 * 2; }

}  // namespace plantkit::detail
