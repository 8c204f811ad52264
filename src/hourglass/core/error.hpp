#pragma once
// Error types shared by every module. Messages are meant for the user: they name the file, key
// or value at fault and, where there is one, the allowed range.
#include <stdexcept>
#include <string>

namespace hourglass {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A bad value, key or type in a configuration file.
class ConfigError : public Error {
 public:
  using Error::Error;
};

// A missing, unreadable, unwritable or corrupt file.
class IoError : public Error {
 public:
  using Error::Error;
};

}  // namespace hourglass
