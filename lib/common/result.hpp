#pragma once
// A small Result<T> (std::expected is C++23; we build C++20). Errors carry a stable machine-readable
// code (snake_case, e.g. "too_few_samples", "nack") and a sentence a person can act on.
#include <string>
#include <utility>
#include <variant>

namespace magcal {

struct Error {
    std::string code;     // stable identifier, part of the contract where it is published
    std::string message;  // human sentence
};

template <typename T>
class Result {
public:
    Result(T value) : v_(std::move(value)) {}             // NOLINT: implicit by design
    Result(Error error) : v_(std::move(error)) {}         // NOLINT
    static Result fail(std::string code, std::string message) { return Error{std::move(code), std::move(message)}; }

    bool ok() const { return v_.index() == 0; }
    explicit operator bool() const { return ok(); }
    T& value() & { return std::get<0>(v_); }
    const T& value() const& { return std::get<0>(v_); }
    T&& value() && { return std::get<0>(std::move(v_)); }
    T* operator->() { return &value(); }
    const T* operator->() const { return &value(); }
    T& operator*() { return value(); }
    const T& operator*() const { return value(); }
    const Error& error() const { return std::get<1>(v_); }

private:
    std::variant<T, Error> v_;
};

// Result<void> equivalent.
class Status {
public:
    Status() = default;
    Status(Error error) : err_(std::move(error)), ok_(false) {}   // NOLINT
    static Status fail(std::string code, std::string message) { return Error{std::move(code), std::move(message)}; }
    bool ok() const { return ok_; }
    explicit operator bool() const { return ok_; }
    const Error& error() const { return err_; }

private:
    Error err_;
    bool ok_ = true;
};

}  // namespace magcal
