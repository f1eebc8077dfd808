#pragma once
// Results of loading and I/O: a value, or a message naming the file, the place and the problem.
// The library never exits and never throws across its API; the app decides what to do with an error.

#include <optional>
#include <string>
#include <utility>

namespace glint {

struct Error {
    std::string message;
};

template <class T>
class [[nodiscard]] Result {
public:
    Result(T value) : m_value(std::move(value)) {}
    Result(Error error) : m_error(std::move(error.message)) {}

    bool ok() const { return m_value.has_value(); }
    explicit operator bool() const { return ok(); }
    const std::string& error() const { return m_error; }
    T& value() & { return *m_value; }
    const T& value() const& { return *m_value; }
    T&& value() && { return std::move(*m_value); }
    T& operator*() & { return *m_value; }
    const T& operator*() const& { return *m_value; }
    T* operator->() { return &*m_value; }
    const T* operator->() const { return &*m_value; }

private:
    std::optional<T> m_value;
    std::string m_error;
};

/// Result of an operation that yields nothing but success or an error.
struct Ok {};
using Status = Result<Ok>;

}  // namespace glint
