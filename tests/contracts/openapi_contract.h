#pragma once
// The OpenAPI document as a contract on real answers: a response the document does not allow (an
// undocumented path, operation, status or media type, or a body outside its schema) is a
// violation. Schemas are checked by valijson (JSON Schema draft 7) after the OpenAPI 3.0 dialect
// is translated (`nullable`), and object schemas are read as closed: a field the server sends but
// the document does not name is a violation too, so the document cannot fall behind the code.
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace uwbfuse::test {

class OpenApiContract {
 public:
  explicit OpenApiContract(nlohmann::json document);
  ~OpenApiContract();
  OpenApiContract(const OpenApiContract&) = delete;
  OpenApiContract& operator=(const OpenApiContract&) = delete;

  // server/api/openapi.json of the source tree (the file the server compiles in and serves).
  static const OpenApiContract& project();

  const nlohmann::json& document() const;

  // What in this answer to `method target` the document does not allow; empty when it conforms.
  std::vector<std::string> violations(std::string_view method, std::string_view target, unsigned status,
                                      std::string_view content_type, std::string_view body) const;

  // Violations of `value` against `schema`, a schema in the document's dialect whose `$ref`s point
  // into the document (e.g. {"$ref": "#/components/schemas/Fix"}).
  std::vector<std::string> violations_of(const nlohmann::json& value, const nlohmann::json& schema) const;

  // The document's path template for a request path ("" when none): /api/v1/runs/3 -> /api/v1/runs/{id}.
  std::string path_template(std::string_view path) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace uwbfuse::test
