/* missing_symbol — test plugin without the edl_plugin_entry symbol. */
#include "edl/plugin.h"
EDL_EXPORT int not_the_entry = 1;
