# dbus/: the D-Bus contract (introspection XML, the source of truth for daemon/dbus codegen),
# the system bus policy and the activation file. Installed where Debian's dbus-daemon looks.
set(MAGCALD_DBUS_SYSTEM_POLICY_DIR "/usr/share/dbus-1/system.d" CACHE PATH "D-Bus system bus policy directory")
set(MAGCALD_DBUS_SYSTEM_SERVICES_DIR "/usr/share/dbus-1/system-services" CACHE PATH "D-Bus system activation files")
set(MAGCALD_DBUS_INTERFACES_DIR "/usr/share/dbus-1/interfaces" CACHE PATH "D-Bus introspection XML directory")

install(FILES org.magcald.Magcald1.conf DESTINATION ${MAGCALD_DBUS_SYSTEM_POLICY_DIR})
install(FILES org.magcald.Magcald1.service DESTINATION ${MAGCALD_DBUS_SYSTEM_SERVICES_DIR})
install(FILES org.magcald.Manager1.xml org.magcald.Sensor1.xml DESTINATION ${MAGCALD_DBUS_INTERFACES_DIR})
