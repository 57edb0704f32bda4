/**
 * @file settings.h
 * @brief The settings' check (settings.c).
 *        Private to the C core and its tests; not installed.
 */
#ifndef TRICAL_SETTINGS_H
#define TRICAL_SETTINGS_H

#include "config.h"

/** TRICAL_OK when every setting is in its range and meets its rule (settings.c), else
 *  TRICAL_ERROR_INVALID_SETTINGS. */
trical_status trical_settings_check(const trical_settings *s);

#endif /* TRICAL_SETTINGS_H */
