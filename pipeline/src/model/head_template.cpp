#include "headbooth/pipeline/model/head_template.h"

#include <mutex>

#include "head_generator.h"

namespace headbooth::pipeline::model {

HeadTemplate generateTemplate(const TemplateParams& params) {
    HeadTemplate t;
    const detail::GridMesh grid = detail::generateGrid(params);
    t.mesh = detail::gridToMesh(grid);
    return t;
}

const HeadTemplate& builtinTemplate() {
    static const HeadTemplate tmpl = generateTemplate();
    return tmpl;
}

}  // namespace headbooth::pipeline::model
