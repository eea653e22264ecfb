// Fixed-capacity containers with inline storage: no heap, ever.
#pragma once

#include <array>
#include <cassert>
#include <cstddef>
#include <new>
#include <type_traits>
#include <utility>

namespace moodcam {

// A vector whose capacity N is a compile-time constant. push beyond N is refused, not grown.
template <typename T, std::size_t N> class FixedVector
{
public:
	FixedVector() = default;
	FixedVector(const FixedVector &other)
	{
		for (const T &v : other)
			pushBack(v);
	}
	FixedVector(FixedVector &&other) noexcept(std::is_nothrow_move_constructible_v<T>)
	{
		for (T &v : other)
			pushBack(std::move(v));
		other.clear();
	}
	FixedVector &operator=(const FixedVector &other)
	{
		if (this != &other) {
			clear();
			for (const T &v : other)
				pushBack(v);
		}
		return *this;
	}
	FixedVector &operator=(FixedVector &&other) noexcept(std::is_nothrow_move_constructible_v<T>)
	{
		if (this != &other) {
			clear();
			for (T &v : other)
				pushBack(std::move(v));
			other.clear();
		}
		return *this;
	}
	~FixedVector() { clear(); }

	static constexpr std::size_t capacity() noexcept { return N; }
	std::size_t size() const noexcept { return size_; }
	bool empty() const noexcept { return size_ == 0; }
	bool full() const noexcept { return size_ == N; }

	// Returns false, and leaves the vector unchanged, when it is full.
	template <typename... Args> bool emplaceBack(Args &&...args)
	{
		if (size_ == N)
			return false;
		new (slot(size_)) T(std::forward<Args>(args)...);
		++size_;
		return true;
	}
	bool pushBack(const T &v) { return emplaceBack(v); }
	bool pushBack(T &&v) { return emplaceBack(std::move(v)); }

	void popBack() noexcept
	{
		assert(size_ > 0);
		--size_;
		std::launder(slot(size_))->~T();
	}
	void clear() noexcept
	{
		while (size_ > 0)
			popBack();
	}

	T &operator[](std::size_t i) noexcept
	{
		assert(i < size_);
		return *std::launder(slot(i));
	}
	const T &operator[](std::size_t i) const noexcept
	{
		assert(i < size_);
		return *std::launder(slot(i));
	}
	T *begin() noexcept { return size_ ? std::launder(slot(0)) : slot(0); }
	T *end() noexcept { return begin() + size_; }
	const T *begin() const noexcept { return size_ ? std::launder(slot(0)) : slot(0); }
	const T *end() const noexcept { return begin() + size_; }
	T &back() noexcept { return (*this)[size_ - 1]; }

private:
	T *slot(std::size_t i) noexcept { return reinterpret_cast<T *>(storage_.data()) + i; }
	const T *slot(std::size_t i) const noexcept { return reinterpret_cast<const T *>(storage_.data()) + i; }

	alignas(T) std::array<std::byte, sizeof(T) * N> storage_;
	std::size_t size_ = 0;
};

// A first-in first-out ring of capacity N with inline storage. Not thread-safe by itself.
template <typename T, std::size_t N> class FixedRing
{
	static_assert(std::is_default_constructible_v<T>, "FixedRing holds default-constructible values");

public:
	static constexpr std::size_t capacity() noexcept { return N; }
	std::size_t size() const noexcept { return size_; }
	bool empty() const noexcept { return size_ == 0; }
	bool full() const noexcept { return size_ == N; }

	bool push(T v)
	{
		if (size_ == N)
			return false;
		items_[(head_ + size_) % N] = std::move(v);
		++size_;
		return true;
	}
	// Removes the oldest element into out; false when empty.
	bool pop(T &out)
	{
		if (size_ == 0)
			return false;
		out = std::move(items_[head_]);
		items_[head_] = T {};
		head_ = (head_ + 1) % N;
		--size_;
		return true;
	}
	const T &front() const noexcept { return items_[head_]; }

private:
	std::array<T, N> items_ {};
	std::size_t head_ = 0;
	std::size_t size_ = 0;
};

} // namespace moodcam
