#pragma once
// Errors of the service layer. The code is the protocol's error code
// (declarations/protocol.json), so a refusal travels to the host unchanged.
#include <stdexcept>
#include <string>

#include "service_decl.hpp"

namespace sw::service {

using Err = decl::Err;

class ServiceError : public std::runtime_error {
 public:
  ServiceError(Err code, const std::string& what) : std::runtime_error(what), code_(code) {}
  [[nodiscard]] Err code() const { return code_; }

 private:
  Err code_;
};

}  // namespace sw::service
