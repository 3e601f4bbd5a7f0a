#pragma once
// The one error type of core: a code a caller can switch on, and a sentence a
// person can read. Codes are stable: the CLI maps them to exit codes.
#include <stdexcept>
#include <string>

namespace sw::core {

enum class ErrorCode : int {
  kIo = 10,             // file missing, unreadable, unwritable
  kFormat = 11,         // file present but not in the expected format
  kSizeMismatch = 12,   // images or calibration of incompatible sizes
  kInvalidArgument = 13,// a parameter outside its documented range
  kNoTexture = 14,      // too little valid disparity to stand behind a result
};

class Error : public std::runtime_error {
 public:
  Error(ErrorCode code, const std::string& what) : std::runtime_error(what), code_(code) {}
  [[nodiscard]] ErrorCode code() const { return code_; }

 private:
  ErrorCode code_;
};

}  // namespace sw::core
