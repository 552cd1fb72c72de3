// json_check: a small JSON checker for the shell tests (so they need no jq).
//
//   json_check                  stdin is one or more JSON values (whitespace between); exit 0 if so
//   json_check --no-error       ... and none is an API error object {"error":{...}}
//   json_check --error          ... and at least one is an API error object
//   json_check POINTER          print the value at the JSON pointer of the first value ("/pose/x")
//
// Exit status 1 with a one-line reason on stderr otherwise.

#include <nlohmann/json.hpp>

#include <iostream>
#include <sstream>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  const std::string arg = argc > 1 ? argv[1] : "";
  std::stringstream in;
  in << std::cin.rdbuf();
  std::vector<nlohmann::json> values;
  try {
    while (true) {
      in >> std::ws;
      if (in.peek() == std::char_traits<char>::eof()) break;
      nlohmann::json v;
      in >> v;
      values.push_back(std::move(v));
    }
  } catch (const nlohmann::json::exception& e) {
    std::cerr << "json_check: not JSON: " << e.what() << "\n";
    return 1;
  }
  if (values.empty()) {
    std::cerr << "json_check: no JSON on stdin\n";
    return 1;
  }
  const auto is_error = [](const nlohmann::json& v) { return v.is_object() && v.contains("error") && v["error"].is_object(); };
  if (arg == "--no-error") {
    for (const auto& v : values) {
      if (is_error(v)) {
        std::cerr << "json_check: unexpected API error: " << v.dump() << "\n";
        return 1;
      }
    }
    return 0;
  }
  if (arg == "--error") {
    for (const auto& v : values) {
      if (is_error(v)) return 0;
    }
    std::cerr << "json_check: expected an API error object\n";
    return 1;
  }
  if (!arg.empty()) {
    try {
      const nlohmann::json& v = values.front().at(nlohmann::json::json_pointer(arg));
      std::cout << (v.is_string() ? v.get<std::string>() : v.dump()) << "\n";
    } catch (const nlohmann::json::exception& e) {
      std::cerr << "json_check: " << arg << ": " << e.what() << "\n";
      return 1;
    }
  }
  return 0;
}
