// Result<T>: the return type of everything that can fail for reasons outside the program (no device, a bad
// model file, a camera unplugged, out of memory). It carries either a value or an Error with a message a user
// can act on and, where Vulkan was involved, the VkResult behind it (as an integer, so that modules without
// Vulkan use the same type). Broken invariants do not use this: see check.hpp.
#pragma once

#include "core/check.hpp"

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <variant>

namespace vkface {

struct Error {
    std::string message;
    std::int32_t vkResult = 0; // a VkResult; 0 (VK_SUCCESS) when the error did not come from Vulkan

    // Prefixes what was being attempted: "loading model.onnx: " + message.
    Error context(std::string_view what) && {
        message = std::string(what) + ": " + message;
        return std::move(*this);
    }
};

template <class T>
class [[nodiscard]] Result {
public:
    Result(T value)
        : state_(std::in_place_index<0>, std::move(value)) {}
    Result(Error error)
        : state_(std::in_place_index<1>, std::move(error)) {}

    bool ok() const { return state_.index() == 0; }
    explicit operator bool() const { return ok(); }

    T& value() & {
        VKFACE_CHECK_MSG(ok(), error().message.c_str());
        return std::get<0>(state_);
    }
    const T& value() const& {
        VKFACE_CHECK_MSG(ok(), error().message.c_str());
        return std::get<0>(state_);
    }
    T&& value() && {
        VKFACE_CHECK_MSG(ok(), error().message.c_str());
        return std::get<0>(std::move(state_));
    }
    T* operator->() { return &value(); }
    const T* operator->() const { return &value(); }
    T& operator*() & { return value(); }
    const T& operator*() const& { return value(); }
    T&& operator*() && { return std::move(*this).value(); }

    const Error& error() const& {
        VKFACE_CHECK(!ok());
        return std::get<1>(state_);
    }
    Error&& error() && {
        VKFACE_CHECK(!ok());
        return std::get<1>(std::move(state_));
    }

private:
    std::variant<T, Error> state_;
};

template <>
class [[nodiscard]] Result<void> {
public:
    Result() = default;
    Result(Error error)
        : error_(std::move(error))
        , failed_(true) {}

    bool ok() const { return !failed_; }
    explicit operator bool() const { return ok(); }
    void value() const { VKFACE_CHECK_MSG(ok(), error_.message.c_str()); }
    const Error& error() const& {
        VKFACE_CHECK(failed_);
        return error_;
    }
    Error&& error() && {
        VKFACE_CHECK(failed_);
        return std::move(error_);
    }

private:
    Error error_;
    bool failed_ = false;
};

inline Error makeError(std::string message, std::int32_t vkResult = 0) {
    return Error{std::move(message), vkResult};
}

} // namespace vkface

#define VKFACE_CONCAT_INNER(a, b) a##b
#define VKFACE_CONCAT(a, b) VKFACE_CONCAT_INNER(a, b)

// Returns the error of a failed Result<...> from the enclosing function.
#define VKFACE_TRY(expr)                                                                                               \
    do {                                                                                                               \
        auto&& vkfaceTryResult = (expr);                                                                               \
        if (!vkfaceTryResult.ok()) {                                                                                   \
            return std::move(vkfaceTryResult).error();                                                                 \
        }                                                                                                              \
    } while (false)

// `VKFACE_ASSIGN(auto x, makeX());` declares x from the value, or returns the error.
#define VKFACE_ASSIGN(lhs, expr) VKFACE_ASSIGN_IMPL(VKFACE_CONCAT(vkfaceAssign, __LINE__), lhs, expr)
#define VKFACE_ASSIGN_IMPL(tmp, lhs, expr)                                                                             \
    auto tmp = (expr);                                                                                                 \
    if (!tmp.ok()) {                                                                                                   \
        return std::move(tmp).error();                                                                                 \
    }                                                                                                                  \
    lhs = std::move(tmp).value()
