#pragma once
// Text for an XML attribute value (the XDMF and VTK files name datasets and files in attributes).
#include <string>

namespace hourglass::io_detail {

inline std::string xml_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

}  // namespace hourglass::io_detail
