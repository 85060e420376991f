// Field table of [logging] (headbooth/config/logging.h).
#include "schema.h"

namespace headbooth::config::detail {

void describe(Schema<LoggingConfig>& s) {
    s.field("level", &LoggingConfig::level, "Level of every category not set below.")
        .names(kLogLevels, {LogLevel::Default});
    s.section("categories", &LoggingConfig::categories,
              "Per-category levels; \"default\" = logging.level. HEADBOOTH_LOG overrides.");
}

void describe(Schema<LogCategoryLevels>& s) {
    s.field("capture", &LogCategoryLevels::capture, "Cameras, GPIO, capture rig.")
        .names(kLogLevels);
    s.field("pipeline", &LogCategoryLevels::pipeline, "Pipeline stages.").names(kLogLevels);
    s.field("display", &LogCategoryLevels::display, "Renderer and screens.").names(kLogLevels);
    s.field("booth", &LogCategoryLevels::booth, "Daemon state machine, sessions.")
        .names(kLogLevels);
    s.field("config", &LogCategoryLevels::config, "Config loading.").names(kLogLevels);
    s.field("batch", &LogCategoryLevels::batch, "Batch reprocessing.").names(kLogLevels);
}

}  // namespace headbooth::config::detail
