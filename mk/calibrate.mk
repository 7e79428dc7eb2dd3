# edl-calibrate reads its calibration file with libyaml.
$(BUILD)/bin/edl-calibrate: TOOL_LIBS := -lyaml
