# CAN database codec and transports (CAN issue).
