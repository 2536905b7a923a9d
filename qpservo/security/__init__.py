"""Security on a network (INTERFACE.md section 4): a private CA, one certificate per role,
mutual TLS and the router's access control list by certificate common name."""
