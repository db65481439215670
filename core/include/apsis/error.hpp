#pragma once

#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace apsis {

// Every way a request to core can fail. The service maps these to gRPC status codes in one place.
enum class ErrorCode {
  kInvalidArgument,  // an input is non-finite, out of range or inconsistent with another input
  kNotConverged,     // an iteration (root finder) did not meet its tolerance within its budget
  kBudgetExceeded,   // a revolution, arc or time budget ran out before the phase ended
  kCancelled,        // the caller's cancellation hook asked to stop
  kInfeasible,       // valid inputs no plan of the chosen strategy can meet (e.g. a time limit
                     // below the minimum transfer time); `violations` names the field at fault
  kTargetMissed,     // the plan ended off its target orbit beyond the stated tolerance
  kInternal,         // a check of core's own consistency failed (a defect, never the input's)
};

// One offending input. `field` is the dotted path of the request field (matching apsis.v1 names).
struct FieldViolation {
  std::string field;
  std::string description;
};

struct Error {
  ErrorCode code;
  std::string message;
  std::vector<FieldViolation> violations;  // non-empty for kInvalidArgument
};

// A value or an Error: core's return type for anything that can fail on bad input.
template <typename T>
class Expected {
 public:
  Expected(T value) : storage_(std::move(value)) {}      // NOLINT(google-explicit-constructor)
  Expected(Error error) : storage_(std::move(error)) {}  // NOLINT(google-explicit-constructor)

  [[nodiscard]] bool ok() const { return std::holds_alternative<T>(storage_); }
  explicit operator bool() const { return ok(); }

  [[nodiscard]] const T& value() const& { return std::get<T>(storage_); }
  [[nodiscard]] T& value() & { return std::get<T>(storage_); }
  [[nodiscard]] T&& value() && { return std::get<T>(std::move(storage_)); }
  [[nodiscard]] const Error& error() const { return std::get<Error>(storage_); }

  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }

 private:
  std::variant<T, Error> storage_;
};

inline Error invalid_argument(std::string field, std::string description) {
  std::string message = field + ": " + description;
  return Error{ErrorCode::kInvalidArgument,
               std::move(message),
               {FieldViolation{std::move(field), std::move(description)}}};
}

}  // namespace apsis
