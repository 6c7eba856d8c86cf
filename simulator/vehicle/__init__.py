"""The motor car: bodies and their DOF, suspensions, the axlebox–journal connection."""
